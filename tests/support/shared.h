#pragma once
// What many tests need once: the message of an nm::Error, one offscreen GL context per size, and the
// golden images' tolerance.
#include <functional>
#include <string>

#include "gl/context.h"
#include "support/image_compare.h"

namespace nm::test {

// The message of the nm::Error `action` throws; empty when it throws none.
std::string errorOf(const std::function<void()>& action);

// One offscreen context per (width, height, samples), made on first use and current on return.
gl::Context& offscreenContext(int width, int height, int samples);

// Golden images: llvmpipe is deterministic, so the slack only lets another Mesa / LLVM round edges
// differently. At most 0.2% of pixels may differ by more than 4/255, and the mean difference must stay
// under 0.15/255 (uploading the procedural map at 8 instead of 16 bits already moves it by 0.23).
inline const ImageTolerance kGoldenTolerance{4, 0.002, 0.15};

}  // namespace nm::test
