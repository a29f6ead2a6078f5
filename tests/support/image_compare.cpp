#include "support/image_compare.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fmt/format.h>

#include "support/test_data.h"

namespace nm::test {

namespace {

int byteOf(float v) { return static_cast<int>(quantize(v, PixelFormat::UInt8)); }

// Where scripts/update-goldens.sh collects the images that do not match (empty: not collecting).
std::filesystem::path candidateDir() {
    const char* env = std::getenv("NMKIT_GOLDEN_CANDIDATES");
    return env && *env ? std::filesystem::path(env) : std::filesystem::path();
}

}  // namespace

std::string ImageDifference::summary() const {
    if (!sameShape) return "images differ in size or channel count";
    return fmt::format("max channel diff {} /255, {:.4f}% of pixels over tolerance, mean abs diff {:.4f} /255",
                       maxChannelDiff, overFraction * 100.0, meanAbsDiff);
}

ImageDifference compareImages(const Image& actual, const Image& expected, const ImageTolerance& tolerance) {
    ImageDifference d;
    d.sameShape = actual.width == expected.width && actual.height == expected.height &&
                  actual.channels == expected.channels && !actual.empty();
    if (!d.sameShape) return d;
    const std::size_t pixels = static_cast<std::size_t>(actual.width) * actual.height;
    std::size_t over = 0;
    double sum = 0.0;
    for (std::size_t p = 0; p < pixels; ++p) {
        int pixelMax = 0;
        for (int c = 0; c < actual.channels; ++c) {
            const std::size_t i = p * actual.channels + c;
            const int diff = std::abs(byteOf(actual.pixels[i]) - byteOf(expected.pixels[i]));
            pixelMax = std::max(pixelMax, diff);
            sum += diff;
        }
        d.maxChannelDiff = std::max(d.maxChannelDiff, pixelMax);
        if (pixelMax > tolerance.maxChannelDiff) ++over;
    }
    d.overFraction = static_cast<double>(over) / static_cast<double>(pixels);
    d.meanAbsDiff = sum / static_cast<double>(pixels * actual.channels);
    return d;
}

Image differenceImage(const Image& actual, const Image& expected) {
    const int w = std::max(actual.width, expected.width), h = std::max(actual.height, expected.height);
    Image diff(w, h, 3);
    for (int y = 0; y < h; ++y) {
        for (int x = 0; x < w; ++x) {
            float* out = diff.at(x, y);
            if (x >= actual.width || y >= actual.height || x >= expected.width || y >= expected.height) {
                out[0] = 1.0f, out[1] = 0.0f, out[2] = 1.0f;  // magenta: outside one of them
                continue;
            }
            int maxDiff = 0;
            for (int c = 0; c < std::min(actual.channels, expected.channels); ++c)
                maxDiff = std::max(maxDiff, std::abs(byteOf(actual.at(x, y)[c]) - byteOf(expected.at(x, y)[c])));
            const float grey = 0.25f * expected.at(x, y)[0];
            const float red = std::min(1.0f, maxDiff * 16.0f / 255.0f);
            out[0] = std::max(grey, red), out[1] = maxDiff ? 0.0f : grey, out[2] = maxDiff ? 0.0f : grey;
        }
    }
    return diff;
}

std::filesystem::path goldenPath(const std::string& name) {
    return std::filesystem::path(NMKIT_GOLDEN_DIR) / (name + ".png");
}

::testing::AssertionResult matchesGolden(const Image& actual, const std::string& name, const ImageTolerance& tolerance) {
    const auto golden = goldenPath(name);
    // The old switch made every comparison pass while it overwrote the goldens; it must not pass silently.
    if (std::getenv("NMKIT_UPDATE_GOLDENS"))
        return ::testing::AssertionFailure() << "NMKIT_UPDATE_GOLDENS is no longer read: unset it and regenerate goldens "
                                                "with scripts/update-goldens.sh";
    const std::filesystem::path candidates = candidateDir();
    if (!candidates.empty() && std::filesystem::weakly_canonical(candidates) ==
                                   std::filesystem::weakly_canonical(golden.parent_path()))
        return ::testing::AssertionFailure() << "NMKIT_GOLDEN_CANDIDATES must not be " << golden.parent_path()
                                             << ": scripts/update-goldens.sh copies candidates there after the run";
    // Collecting never changes the verdict: the image is written as a candidate, and the test still fails.
    auto collect = [&]() -> std::string {
        if (candidates.empty()) return "";
        std::filesystem::create_directories(candidates);
        writeImage(candidates / (name + ".png"), actual, PixelFormat::UInt8);
        return "; wrote the candidate " + (candidates / (name + ".png")).string();
    };
    if (!std::filesystem::exists(golden)) {
        const std::string wrote = collect();
        return ::testing::AssertionFailure() << "no golden " << golden << wrote
                                             << " (make it with scripts/update-goldens.sh and look at it)";
    }
    const Image expected = readImage(golden);
    const ImageDifference d = compareImages(actual, expected, tolerance);
    const bool pass = d.sameShape && d.overFraction <= tolerance.maxOverFraction && d.meanAbsDiff <= tolerance.maxMeanAbsDiff;
    std::printf("[golden %s] %s (tolerance: channel diff > %d on at most %.4f%% of pixels, mean <= %.4f)\n",
                name.c_str(), d.summary().c_str(), tolerance.maxChannelDiff, tolerance.maxOverFraction * 100.0,
                tolerance.maxMeanAbsDiff);
    if (pass) return ::testing::AssertionSuccess();
    // Beside the test's scratch folder, without wiping what the test put there.
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const auto dir = nm::test::scratchRoot() /
                     (std::string(info->test_suite_name()) + "." + info->name());
    std::filesystem::create_directories(dir);
    writeImage(dir / (name + ".actual.png"), actual, PixelFormat::UInt8);
    writeImage(dir / (name + ".diff.png"), differenceImage(actual, expected), PixelFormat::UInt8);
    const std::string wrote = collect();
    return ::testing::AssertionFailure() << "image differs from golden " << golden << ": " << d.summary()
                                         << fmt::format(" [{}x{}x{} vs {}x{}x{}]", actual.width, actual.height,
                                                        actual.channels, expected.width, expected.height,
                                                        expected.channels)
                                         << "; wrote " << (dir / (name + ".actual.png")) << " and "
                                         << (dir / (name + ".diff.png")) << wrote;
}

}  // namespace nm::test
