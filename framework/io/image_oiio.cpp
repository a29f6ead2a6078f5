// The OpenImageIO back end of io/image.h, built as the module nmkit_image_oiio that io/image.cpp
// loads on first use (see io/image_backend.h). The only file that includes OpenImageIO: it bundles
// its own copy of fmt, which must not meet ours. Nothing here throws across the module boundary.
#include <cstdint>
#include <exception>
#include <string>
#include <type_traits>
#include <vector>

#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include "io/image_backend.h"

namespace {

bool readWithOiio(const char* path, nm::Image& image, std::string& error) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // STACK.md pitfall 2
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) {
        error = "cannot read the image: " + OIIO::geterror();
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    const std::string size = std::to_string(spec.width) + "x" + std::to_string(spec.height) + "x" +
                             std::to_string(spec.nchannels);
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
        error = "the image has an invalid size " + size;
        return false;
    }
    if (spec.depth != 1 || spec.deep) {
        error = "volume and deep images are not supported (a 2D image was expected)";
        return false;
    }
    // A header is checked before anything is allocated for it: a few bytes must not claim gigabytes.
    const std::uint64_t values = std::uint64_t(spec.width) * std::uint64_t(spec.height) * std::uint64_t(spec.nchannels);
    if (spec.width > nm::kMaxImageSide || spec.height > nm::kMaxImageSide) {
        error = "the image claims " + size + "; at most " + std::to_string(nm::kMaxImageSide) +
                " pixels a side were expected";
        return false;
    }
    if (values > nm::kMaxImageValues) {
        error = "the image claims " + size + " values, more than the " + std::to_string(nm::kMaxImageValues) +
                " (e.g. 8192x8192x4) nmkit reads";
        return false;
    }
    image = nm::Image(spec.width, spec.height, spec.nchannels);
    // Read in the file's own type and convert here: asking OIIO to convert makes it allocate a
    // scanline buffer of up to 16 MB per call (and more for a lying header).
    const OIIO::TypeDesc native = spec.channelformats.empty() ? spec.format : OIIO::TypeDesc::FLOAT;
    if (native == OIIO::TypeDesc::FLOAT) {
        if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data())) {
            error = "cannot decode the image: " + in->geterror();
            return false;
        }
    } else {
        std::vector<unsigned char> raw(values * native.size());
        if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UNKNOWN, raw.data())) {
            error = "cannot decode the image: " + in->geterror();
            return false;
        }
        if (!OIIO::convert_pixel_values(native, raw.data(), OIIO::TypeDesc::FLOAT, image.pixels.data(),
                                        static_cast<int>(values))) {
            error = "cannot convert the image's pixel type to float";
            return false;
        }
    }
    in->close();
    return true;
}

bool writeWithOiio(const char* path, int width, int height, int channels, nm::PixelFormat format, const void* pixels,
                   std::string& error) {
    auto out = OIIO::ImageOutput::create(path);
    if (!out) {
        error = "no image writer for this file extension: " + OIIO::geterror();
        return false;
    }
    const OIIO::TypeDesc type = format == nm::PixelFormat::UInt8    ? OIIO::TypeDesc::UINT8
                                : format == nm::PixelFormat::UInt16 ? OIIO::TypeDesc::UINT16
                                                                    : OIIO::TypeDesc::FLOAT;
    OIIO::ImageSpec spec(width, height, channels, type);
    spec.attribute("oiio:UnassociatedAlpha", 1);
    const std::string name = path;
    if (OIIO::Strutil::iends_with(name, ".exr")) spec.attribute("compression", "zip");
    if (!out->open(name, spec)) {
        error = "cannot open the image for writing: " + out->geterror();
        return false;
    }
    if (!out->write_image(type, pixels)) {
        error = "cannot write the image: " + out->geterror();
        return false;
    }
    if (!out->close()) {
        error = "cannot finish the image: " + out->geterror();
        return false;
    }
    return true;
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) bool nmkit_image_read(const char* path, nm::Image* image, std::string* error) {
    try {
        return readWithOiio(path, *image, *error);
    } catch (const std::exception& e) {
        *error = std::string("cannot read the image: ") + e.what();
        return false;
    }
}

__attribute__((visibility("default"))) bool nmkit_image_write(const char* path, int width, int height, int channels,
                                                              int format, const void* pixels, std::string* error) {
    try {
        return writeWithOiio(path, width, height, channels, static_cast<nm::PixelFormat>(format), pixels, *error);
    } catch (const std::exception& e) {
        *error = std::string("cannot write the image: ") + e.what();
        return false;
    }
}
}

// Checked at compile time: the module's entry points have the types the loader expects.
static_assert(std::is_same_v<decltype(&nmkit_image_read), NmkitImageReadFn>);
static_assert(std::is_same_v<decltype(&nmkit_image_write), NmkitImageWriteFn>);
