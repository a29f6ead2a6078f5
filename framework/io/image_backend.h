#pragma once
// The interface between the image layer (io/image.cpp, linked into every program) and its
// OpenImageIO back end (io/image_oiio.cpp), a module the layer loads with dlopen on first use:
// OpenImageIO pulls in ~260 shared libraries that take ~0.3 s to load and relocate, which
// programs that read no image (or only plain PNGs, and write only PNGs, see image.cpp) should not
// pay before main.
// Plain C signatures: no exception crosses the boundary; errors come back as text.
#include <cstdint>
#include <string>

#include "io/image.h"

extern "C" {

// Reads `path` into `image` (float, row 0 at the top, values in [0,1] for integer files), refusing
// more than `maxValues` values or `maxSide` pixels a side (nm::ImageLimits) before allocating.
// Returns false with the reason in `error` (without the path).
using NmkitImageReadFn = bool (*)(const char* path, std::uint64_t maxValues, int maxSide, nm::Image* image,
                                  std::string* error);
// Writes width x height x channels interleaved values of `pixels` (uint8, uint16 or float as
// `format` = nm::PixelFormat says, already quantised) to `path`, the format following its extension.
using NmkitImageWriteFn = bool (*)(const char* path, int width, int height, int channels, int format,
                                   const void* pixels, std::string* error);
}

namespace nm::image_backend {
inline constexpr const char* kReadSymbol = "nmkit_image_read";
inline constexpr const char* kWriteSymbol = "nmkit_image_write";
// The error when a decoder wrote past the pixel buffer (fuzz_image treats it as a bug).
inline constexpr const char* kOverrunMessage = "the decoder wrote past the end of the image buffer (an OpenImageIO bug)";

// Why an image (or one of its tiles: `what` names it) claiming width x height x channels is refused,
// or "" when `limits` allow it: one wording for the layer's own PNG decoder and the module.
inline std::string oversizeReason(const std::string& what, std::uint64_t width, std::uint64_t height,
                                  std::uint64_t channels, const ImageLimits& limits) {
    const std::string size = std::to_string(width) + "x" + std::to_string(height) + "x" + std::to_string(channels);
    if (width > static_cast<std::uint64_t>(limits.maxSide) || height > static_cast<std::uint64_t>(limits.maxSide))
        return what + " claims " + size + "; at most " + std::to_string(limits.maxSide) +
               " pixels a side were expected";
    if (width * height * channels > limits.maxValues)
        return what + " claims " + size + " values, more than the " + std::to_string(limits.maxValues) +
               " nmkit reads";
    return {};
}
}  // namespace nm::image_backend
