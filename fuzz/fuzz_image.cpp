// libFuzzer target: nm::readImage. The first byte picks the file extension (OpenImageIO tries the
// format the extension names first, then the others), the rest is the file.
#include <cmath>
#include <exception>
#include <typeinfo>

#include <fmt/format.h>

#include "core/error.h"
#include "io/image.h"
#include "support.h"

// OpenImageIO's PNG reader leaks its error string when libpng longjmps out of its read callback
// (PNGInput::PngReadCallback, OIIO 2.4). Suppressing it needs full stacks (OIIO has no frame pointers).
// Only that third-party frame is suppressed; every leak in nmkit's own code is still reported.
extern "C" const char* __asan_default_options() { return "fast_unwind_on_malloc=0"; }
extern "C" const char* __lsan_default_suppressions() { return "leak:OpenImageIO_v2_4::PNGInput::PngReadCallback\n"; }

namespace {
// The formats nmkit documents first; the others are what OpenImageIO falls back to.
constexpr const char* kExtensions[] = {".png", ".tga", ".exr", ".tif", ".jpg", ".hdr", ".bmp", ".ppm"};
constexpr std::size_t kExtensionCount = sizeof kExtensions / sizeof kExtensions[0];
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    const auto path = nm::fuzz::inputFile(data + 1, size - 1, kExtensions[data[0] % kExtensionCount]);
    nm::Image image;
    try {
        image = nm::readImage(path);
    } catch (const nm::Error&) {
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
