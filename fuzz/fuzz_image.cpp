// libFuzzer target: nm::readImage. The first byte picks the file extension (and so the reader, but
// for PNGs, which libpng reads whatever their name), the rest is the file.
#include <cmath>
#include <cstring>
#include <exception>
#include <typeinfo>

#include <fmt/format.h>

#include "core/error.h"
#include "io/image.h"
#include "io/image_backend.h"
#include "support.h"

namespace {
// Smaller than readImage's defaults (2^28 values, 65,536 a side), which run the same code: a few
// bytes claiming a 1 GiB image made every such input allocate and clear it (~7 ms an input).
constexpr nm::ImageLimits kLimits{std::uint64_t(1) << 18, 4096};
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const auto path = nm::fuzz::inputFile(data + 1, size - 1, nm::fuzz::kImageExtensions[data[0] % nm::fuzz::kImageExtensionCount]);
    nm::Image image;
    try {
        image = nm::readImage(path, kLimits);
    } catch (const nm::Error& e) {
        // The guard band after the pixels caught a decoder writing past them.
        if (std::strstr(e.what(), nm::image_backend::kOverrunMessage)) nm::fuzz::bug(e.what());
        return 0;
    } catch (const std::exception& e) {
        nm::fuzz::bug(fmt::format("readImage threw {} instead of nm::Error: {}", typeid(e).name(), e.what()));
    }
    if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
        image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
        nm::fuzz::bug(fmt::format("readImage returned an inconsistent image {}x{}x{} with {} values", image.width,
                                  image.height, image.channels, image.pixels.size()));
    for (float v : image.pixels)
        if (!std::isfinite(v)) nm::fuzz::bug("readImage returned a non-finite pixel value");
    return 0;
}
