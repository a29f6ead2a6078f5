#include "io/image.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <string>
#include <vector>

#include <OpenImageIO/imageio.h>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/path_util.h"
#include "io/exr_header_check.h"

// The only file that includes OpenImageIO: it bundles its own copy of fmt, which must not meet ours.

namespace nm {

PixelFormat defaultFormatFor(const std::filesystem::path& path) {
    return lowerExtension(path) == ".exr" ? PixelFormat::Float32 : PixelFormat::UInt8;
}

unsigned quantize(float v, PixelFormat format) {
    const float scale = format == PixelFormat::UInt16 ? 65535.0f : 255.0f;
    if (!(v > 0.0f)) return 0;  // also maps NaN to 0
    if (v >= 1.0f) return static_cast<unsigned>(scale);
    return static_cast<unsigned>(std::lround(v * scale));
}

namespace {

// OpenEXR trusts its header's sizes (see exr_header_check.h): check them first, whatever the extension,
// since OpenImageIO tries every reader on a file its extension's reader rejects.
void checkHeaderBeforeDecoding(const std::filesystem::path& path) {
    constexpr std::uint64_t kHeaderBytesChecked = std::uint64_t(4) << 20;
    std::error_code error;
    const std::uint64_t fileSize = std::filesystem::file_size(path, error);
    if (error) fail(path, "cannot read the image: " + error.message());
    std::ifstream file(path, std::ios::binary);
    std::vector<std::uint8_t> prefix(std::min<std::uint64_t>(fileSize, 4));
    if (!file.read(reinterpret_cast<char*>(prefix.data()), static_cast<std::streamsize>(prefix.size())))
        fail(path, "cannot read the image's first bytes");
    if (!looksLikeExr(prefix)) return;
    prefix.resize(std::min(fileSize, kHeaderBytesChecked));
    if (!file.read(reinterpret_cast<char*>(prefix.data()) + 4, static_cast<std::streamsize>(prefix.size() - 4)))
        fail(path, "cannot read the image's header");
    checkExrHeader(prefix, fileSize, path, kMaxImageValues);
}

}  // namespace

Image readImage(const std::filesystem::path& path) {
    checkHeaderBeforeDecoding(path);
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);  // STACK.md pitfall 2
    auto in = OIIO::ImageInput::open(path.string(), &config);
    if (!in) fail(path, "cannot read the image: " + OIIO::geterror());
    const OIIO::ImageSpec& spec = in->spec();
    const std::string size = std::to_string(spec.width) + "x" + std::to_string(spec.height) + "x" +
                             std::to_string(spec.nchannels);
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0)
        fail(path, "the image has an invalid size " + size);
    if (spec.depth != 1 || spec.deep) fail(path, "volume and deep images are not supported (a 2D image was expected)");
    // A header is checked before anything is allocated for it: a few bytes must not claim gigabytes.
    const std::uint64_t values = std::uint64_t(spec.width) * std::uint64_t(spec.height) * std::uint64_t(spec.nchannels);
    if (values > kMaxImageValues)
        fail(path, "the image claims " + size + " values, more than the " + std::to_string(kMaxImageValues) +
                       " (e.g. 8192x8192x4) nmkit reads");
    Image image(spec.width, spec.height, spec.nchannels);
    // Read in the file's own type and convert here: asking OIIO to convert makes it allocate a
    // scanline buffer of up to 16 MB per call (and more for a lying header).
    const OIIO::TypeDesc native = spec.channelformats.empty() ? spec.format : OIIO::TypeDesc::FLOAT;
    if (native == OIIO::TypeDesc::FLOAT) {
        if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::FLOAT, image.pixels.data()))
            fail(path, "cannot decode the image: " + in->geterror());
    } else {
        std::vector<unsigned char> raw(values * native.size());
        if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UNKNOWN, raw.data()))
            fail(path, "cannot decode the image: " + in->geterror());
        if (!OIIO::convert_pixel_values(native, raw.data(), OIIO::TypeDesc::FLOAT, image.pixels.data(),
                                        static_cast<int>(values)))
            fail(path, "cannot convert the image's pixel type to float");
    }
    in->close();
    for (float v : image.pixels)
        if (!std::isfinite(v)) fail(path, "the image holds a NaN or infinite value");
    return image;
}

void writeImage(const std::filesystem::path& path, const Image& image, PixelFormat format) {
    if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
        image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
        fail(path, "refusing to write an image with an inconsistent size");
    const std::string ext = lowerExtension(path);
    if (format == PixelFormat::UInt16 && (ext == ".tga" || ext == ".jpg" || ext == ".jpeg"))
        fail(path, "this file format cannot store 16-bit pixels; use .png or .exr");

    writeAtomically(path, [&](const std::filesystem::path& tmp) {
        auto out = OIIO::ImageOutput::create(tmp.string());
        if (!out) fail(path, "no image writer for this file extension: " + OIIO::geterror());
        OIIO::TypeDesc type = format == PixelFormat::UInt8    ? OIIO::TypeDesc::UINT8
                              : format == PixelFormat::UInt16 ? OIIO::TypeDesc::UINT16
                                                              : OIIO::TypeDesc::FLOAT;
        OIIO::ImageSpec spec(image.width, image.height, image.channels, type);
        spec.attribute("oiio:UnassociatedAlpha", 1);
        if (ext == ".exr") spec.attribute("compression", "zip");
        if (!out->open(tmp.string(), spec)) fail(path, "cannot open the image for writing: " + out->geterror());
        bool ok;
        if (format == PixelFormat::Float32) {
            ok = out->write_image(OIIO::TypeDesc::FLOAT, image.pixels.data());
        } else if (format == PixelFormat::UInt16) {
            std::vector<std::uint16_t> q(image.pixels.size());
            for (std::size_t i = 0; i < q.size(); ++i) q[i] = static_cast<std::uint16_t>(quantize(image.pixels[i], format));
            ok = out->write_image(OIIO::TypeDesc::UINT16, q.data());
        } else {
            std::vector<std::uint8_t> q(image.pixels.size());
            for (std::size_t i = 0; i < q.size(); ++i) q[i] = static_cast<std::uint8_t>(quantize(image.pixels[i], format));
            ok = out->write_image(OIIO::TypeDesc::UINT8, q.data());
        }
        if (!ok) fail(path, "cannot write the image: " + out->geterror());
        if (!out->close()) fail(path, "cannot finish the image: " + out->geterror());
    });
}

}  // namespace nm
