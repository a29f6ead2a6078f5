#pragma once
// Golden-image comparison. Metric, on 8-bit values (0..255) of every channel of every pixel:
//   maxChannelDiff      a channel differing by more than this makes its pixel "over"
//   maxOverFraction     at most this fraction of pixels may be over
//   maxMeanAbsDiff      mean absolute channel difference over the whole image, in 8-bit units
// A size or channel-count mismatch always fails.
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "io/image.h"

namespace nm::test {

struct ImageTolerance {
    int maxChannelDiff = 2;
    double maxOverFraction = 0.001;
    double maxMeanAbsDiff = 0.25;
};

struct ImageDifference {
    bool sameShape = false;
    int maxChannelDiff = 0;       // largest channel difference seen
    double overFraction = 0.0;    // pixels with a channel difference > tolerance.maxChannelDiff
    double meanAbsDiff = 0.0;
    std::string summary() const;
};

ImageDifference compareImages(const Image& actual, const Image& expected, const ImageTolerance& tolerance);
// Grey where equal, red scaled by the largest channel difference (x16), so small differences show.
Image differenceImage(const Image& actual, const Image& expected);

// Compares `actual` with tests/golden/NAME.png. On failure it writes NAME.actual.png and NAME.diff.png
// into the test's scratch folder and reports the numbers. Nothing makes it pass without a match: with
// NMKIT_GOLDEN_CANDIDATES=DIR (set by scripts/update-goldens.sh, the one way to update goldens) a
// missing or differing golden also writes DIR/NAME.png, and the comparison still fails; the script
// copies the candidates into tests/golden/ afterwards and reruns the comparisons. The retired
// NMKIT_UPDATE_GOLDENS makes every comparison fail.
::testing::AssertionResult matchesGolden(const Image& actual, const std::string& name,
                                         const ImageTolerance& tolerance = {});

std::filesystem::path goldenPath(const std::string& name);

}  // namespace nm::test
