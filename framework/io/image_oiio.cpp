// The OpenImageIO back end of io/image.h, built as the module nmkit_image_oiio that io/image.cpp
// loads on first use (see io/image_backend.h). The only file that includes OpenImageIO: it bundles
// its own copy of fmt, which must not meet ours. Nothing here throws across the module boundary.
#include <algorithm>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <type_traits>
#include <vector>

#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>
#include <OpenImageIO/strutil.h>

#include "io/image_backend.h"

namespace {

// The file's extension picks its reader (PNGs never come here, see io/image.cpp). OpenImageIO would
// otherwise offer a file its reader rejects to every other reader (RAW, WebP, ...), which buries the
// reader's own reason under the last one's and cost ~1 ms a file in allocations.
const bool kExtensionPicksReader = [] { return OIIO::attribute("try_all_readers", 0); }();

constexpr std::size_t kGuardBytes = 4096;
constexpr unsigned char kGuardByte = 0xA5;

bool readWithOiio(const char* path, const nm::ImageLimits& limits, nm::Image& image, std::string& error) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // STACK.md pitfall 2
    auto in = OIIO::ImageInput::open(path, &config);
    if (!in) {
        error = "cannot read the image: " + OIIO::geterror();
        return false;
    }
    const OIIO::ImageSpec& spec = in->spec();
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0) {
        error = "the image has an invalid size " + std::to_string(spec.width) + "x" + std::to_string(spec.height) +
                "x" + std::to_string(spec.nchannels);
        return false;
    }
    if (spec.depth != 1 || spec.deep) {
        error = "volume and deep images are not supported (a 2D image was expected)";
        return false;
    }
    // A header is checked before anything is allocated for it: a few bytes must not claim gigabytes.
    error = nm::image_backend::oversizeReason("the image", spec.width, spec.height, spec.nchannels, limits);
    if (!error.empty()) return false;
    // OpenImageIO 2.4 converts CMYK TIFFs to RGB with buffers sized for the wrong channel count:
    // valgrind shows heap writes past the end for tiled 16-bit ones (and issue #5315 for 1-4 bits).
    const int photometric = spec.get_int_attribute("tiff:PhotometricInterpretation", -1);
    if (photometric == 5) {
        error = "CMYK TIFFs are not supported (a grey, RGB or RGBA image was expected)";
        return false;
    }
    // "Min is white" is defined for grey images only; on an RGB one OpenImageIO 2.4 inverted values
    // past the end of the buffer (fuzz_image's input: 3 x 882, zip, 32 rows a strip).
    if (photometric == 0 && spec.nchannels > 2) {
        error = "a min-is-white TIFF must be grey (1 channel, or 2 with alpha), not " +
                std::to_string(spec.nchannels) + " channels";
        return false;
    }
    // A tile is decoded into a buffer of its own size, whatever the image's.
    if (spec.tile_width > 0) {
        if (spec.tile_height <= 0 || spec.tile_depth > 1) {
            error = "the image claims tiles of " + std::to_string(spec.tile_width) + "x" +
                    std::to_string(spec.tile_height) + "x" + std::to_string(spec.tile_depth) +
                    " pixels; 2D tiles were expected";
            return false;
        }
        error = nm::image_backend::oversizeReason("each tile", spec.tile_width, spec.tile_height, spec.nchannels, limits);
        if (!error.empty()) return false;
    }
    image.width = spec.width;
    image.height = spec.height;
    image.channels = spec.nchannels;
    const std::size_t values = std::size_t(spec.width) * std::size_t(spec.height) * std::size_t(spec.nchannels);
    // The file's own pixels, read straight into one buffer and converted here: read_image keeps a
    // buffer of 256 rows per call, whatever the image's height (a 1-row image 65,536 RGBA floats wide
    // costs 256 MB), and converts through another.
    const bool allFloat = spec.channelformats.empty() && spec.format == OIIO::TypeDesc::FLOAT;
    const std::size_t bytes = spec.image_bytes(true);
    std::vector<unsigned char> raw;
    // A guard band after the pixels: OpenImageIO 2.4's readers have written past their buffer (see
    // below and fuzz_regression_test); one that does is an error here, not a corrupted heap.
    constexpr std::size_t kGuardFloats = kGuardBytes / sizeof(float);
    if (allFloat) {
        image.pixels.reserve(values + kGuardFloats);  // so dropping the guard later moves nothing
        image.pixels.resize(values + kGuardFloats);
    } else {
        image.pixels.resize(values);
        raw.resize(bytes + kGuardBytes);
    }
    auto* native = allFloat ? reinterpret_cast<unsigned char*>(image.pixels.data()) : raw.data();
    std::fill(native + bytes, native + bytes + kGuardBytes, kGuardByte);
    // Not read_native_tiles: it writes whole tiles, past the buffer's end when the image is not a
    // multiple of the tile size (found by fuzz_image). read_tiles clips them, one row of tiles at a time.
    const bool read = spec.tile_width > 0
                          ? in->read_tiles(0, 0, spec.x, spec.x + spec.width, spec.y, spec.y + spec.height, spec.z,
                                           spec.z + 1, 0, spec.nchannels, OIIO::TypeDesc::UNKNOWN, native)
                          : in->read_native_scanlines(0, 0, spec.y, spec.y + spec.height, spec.z, 0, spec.nchannels,
                                                      native);
    if (std::any_of(native + bytes, native + bytes + kGuardBytes, [](unsigned char b) { return b != kGuardByte; })) {
        error = std::string(nm::image_backend::kOverrunMessage);
        return false;
    }
    if (allFloat) image.pixels.resize(values);
    if (!read) {
        error = "cannot decode the image: " + in->geterror();
        return false;
    }
    if (spec.channelformats.empty() && !allFloat) {  // one type for every channel: one pass
        if (!OIIO::convert_pixel_values(spec.format, raw.data(), OIIO::TypeDesc::FLOAT, image.pixels.data(),
                                        static_cast<int>(image.pixels.size()))) {
            error = "cannot convert the image's pixel type to float";
            return false;
        }
        in->close();
        return true;
    }
    // Channel by channel: a file may store each in its own type (an EXR with half and float).
    const OIIO::stride_t pixelBytes = static_cast<OIIO::stride_t>(spec.pixel_bytes(true));
    const OIIO::stride_t floatPixel = static_cast<OIIO::stride_t>(sizeof(float)) * spec.nchannels;
    std::size_t offset = 0;
    for (int c = 0; c < spec.nchannels && !allFloat; ++c) {
        const OIIO::TypeDesc type = spec.channelformat(c);
        if (!OIIO::convert_image(1, spec.width, spec.height, 1, raw.data() + offset, type, pixelBytes,
                                 pixelBytes * spec.width, OIIO::AutoStride, image.pixels.data() + c,
                                 OIIO::TypeDesc::FLOAT, floatPixel, floatPixel * spec.width, OIIO::AutoStride)) {
            error = "cannot convert the image's pixel type to float";
            return false;
        }
        offset += type.size();
    }
    in->close();
    return true;
}

bool writeFile(const char* path, const std::vector<unsigned char>& bytes, std::string& error) {
    std::FILE* file = std::fopen(path, "wb");
    if (!file) {
        error = std::string("cannot open the image for writing: ") + std::strerror(errno);
        return false;
    }
    const bool written = std::fwrite(bytes.data(), 1, bytes.size(), file) == bytes.size() && std::fflush(file) == 0;
    const int savedErrno = errno;
    if (std::fclose(file) != 0 || !written) {
        error = std::string("cannot write the image: ") + std::strerror(written ? errno : savedErrno);
        return false;
    }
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
    // OpenImageIO's TGA writer reports success when the disk fills (or RLIMIT_FSIZE ends the file)
    // half-way, so the file is encoded in memory and written here, each write checked.
    std::vector<unsigned char> encoded;
    OIIO::Filesystem::IOVecOutput memory(encoded);
    const bool inMemory = out->supports("ioproxy") && out->set_ioproxy(&memory);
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
    return !inMemory || writeFile(path, encoded, error);
}

}  // namespace

extern "C" {

__attribute__((visibility("default"))) bool nmkit_image_read(const char* path, std::uint64_t maxValues, int maxSide,
                                                             nm::Image* image, std::string* error) {
    try {
        return readWithOiio(path, nm::ImageLimits{maxValues, maxSide}, *image, *error);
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
