// The image layer's entry points. Files go through OpenImageIO, loaded on first use from the module
// built from io/image_oiio.cpp (io/image_backend.h says why), except plain 8- and 16-bit PNGs
// (grey, grey+alpha, RGB, RGBA without palette or tRNS), which libpng decodes here to exactly the
// values OpenImageIO gives (tests/unit/image_test.cpp compares both), so the viewer starts without
// loading OpenImageIO at all. Anything else, and any PNG libpng rejects, goes to OpenImageIO.
#include "io/image.h"

#include <dlfcn.h>
#include <png.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/path_util.h"
#include "io/exr_header_check.h"
#include "io/image_backend.h"

namespace nm {
namespace {

struct Backend {
    NmkitImageReadFn read = nullptr;
    NmkitImageWriteFn write = nullptr;
};

std::filesystem::path executableDir() {
    std::error_code ec;
    const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
    return ec ? std::filesystem::path() : exe.parent_path();
}

// The module is never unloaded: OpenImageIO keeps global state, and sanitizers symbolise better.
Backend loadBackend() {
    std::vector<std::string> candidates;
    if (const char* env = std::getenv("NMKIT_IMAGE_PLUGIN"); env && *env) candidates.emplace_back(env);
    // Beside the program (bin/ and lib/ of a build or install tree), then where the build put it.
    if (const auto dir = executableDir(); !dir.empty())
        candidates.push_back((dir.parent_path() / "lib" / NMKIT_IMAGE_PLUGIN_NAME).string());
    candidates.emplace_back(NMKIT_IMAGE_PLUGIN_PATH);
    std::string tried;
    for (const auto& candidate : candidates) {
        void* handle = dlopen(candidate.c_str(), RTLD_NOW | RTLD_LOCAL);
        if (!handle) {
            tried += "\n  " + std::string(dlerror());
            continue;
        }
        Backend b;
        b.read = reinterpret_cast<NmkitImageReadFn>(dlsym(handle, image_backend::kReadSymbol));
        b.write = reinterpret_cast<NmkitImageWriteFn>(dlsym(handle, image_backend::kWriteSymbol));
        if (b.read && b.write) return b;
        tried += "\n  " + candidate + ": not an nmkit image module (entry points missing)";
    }
    throw Error("image I/O: cannot load the OpenImageIO back end (set NMKIT_IMAGE_PLUGIN to its path); tried:" + tried);
}

const Backend& backend() {
    static const Backend b = loadBackend();  // thread-safe, once
    return b;
}

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};

struct PngHeader {
    png_uint_32 width = 0, height = 0;
    int bitDepth = 0, colorType = 0, channels = 0;
};

// Decodes a plain PNG (see the top) into `image`; false for anything else or on any libpng error,
// which OpenImageIO then reads or reports. Every object with a destructor is declared before
// setjmp, so libpng's longjmp skips no destructor.
bool readPlainPng(std::FILE* file, Image& image) {
    // Errors jump back to setjmp below, silently; warnings (e.g. about an sRGB profile) are dropped.
    png_structp png = png_create_read_struct(
        PNG_LIBPNG_VER_STRING, nullptr, [](png_structp p, png_const_charp) { png_longjmp(p, 1); },
        [](png_structp, png_const_charp) {});
    if (!png) return false;
    png_infop info = png_create_info_struct(png);
    std::vector<png_bytep> rows;
    volatile bool ok = false;
    if (info && setjmp(png_jmpbuf(png)) == 0) {
        png_init_io(png, file);
        png_read_info(png, info);
        PngHeader h;
        h.width = png_get_image_width(png, info);
        h.height = png_get_image_height(png, info);
        h.bitDepth = png_get_bit_depth(png, info);
        h.colorType = png_get_color_type(png, info);
        h.channels = png_get_channels(png, info);
        const bool plainType = h.colorType == PNG_COLOR_TYPE_GRAY || h.colorType == PNG_COLOR_TYPE_GRAY_ALPHA ||
                               h.colorType == PNG_COLOR_TYPE_RGB || h.colorType == PNG_COLOR_TYPE_RGB_ALPHA;
        const std::uint64_t values = std::uint64_t(h.width) * h.height * static_cast<std::uint64_t>(h.channels);
        if (plainType && (h.bitDepth == 8 || h.bitDepth == 16) && !png_get_valid(png, info, PNG_INFO_tRNS) &&
            h.width > 0 && h.height > 0 && values <= kMaxImageValues && h.width <= kMaxImageSide &&
            h.height <= kMaxImageSide) {
            const int w = static_cast<int>(h.width), ht = static_cast<int>(h.height);
            image = Image(w, ht, h.channels);
            if (h.bitDepth == 16) png_set_swap(png);  // big-endian in the file
            png_set_interlace_handling(png);
            png_read_update_info(png, info);
            const std::size_t rowValues = static_cast<std::size_t>(w) * h.channels;
            // Decoded into the float buffer's storage (as many bytes or fewer), then widened in
            // place from the end, so no second full-size buffer is needed.
            auto* bytes = reinterpret_cast<png_bytep>(image.pixels.data());
            rows.resize(h.height);
            const std::size_t rowBytes = rowValues * (h.bitDepth == 16 ? 2 : 1);
            for (int y = 0; y < ht; ++y) rows[y] = bytes + y * rowBytes;
            png_read_image(png, rows.data());
            png_read_end(png, nullptr);
            const std::size_t n = rowValues * ht;
            // As OpenImageIO converts: value times (1 / max), in float.
            if (h.bitDepth == 8) {
                const float scale = 1.0f / 255.0f;
                for (std::size_t i = n; i-- > 0;) image.pixels[i] = static_cast<float>(bytes[i]) * scale;
            } else {
                const float scale = 1.0f / 65535.0f;
                const auto* shorts = reinterpret_cast<const std::uint16_t*>(bytes);
                for (std::size_t i = n; i-- > 0;) {
                    std::uint16_t v;
                    std::memcpy(&v, shorts + i, sizeof v);
                    image.pixels[i] = static_cast<float>(v) * scale;
                }
            }
            ok = true;
        }
    }
    png_destroy_read_struct(&png, info ? &info : nullptr, nullptr);
    if (!ok) image = Image();
    return ok;
}

bool hasPngSignature(std::FILE* file) {
    png_byte signature[8];
    const bool png = std::fread(signature, 1, 8, file) == 8 && png_sig_cmp(signature, 0, 8) == 0;
    std::rewind(file);
    return png;
}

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
    checkExrHeader(prefix, fileSize, path, kMaxImageValues, kMaxImageSide);
}

}  // namespace

PixelFormat defaultFormatFor(const std::filesystem::path& path) {
    return lowerExtension(path) == ".exr" ? PixelFormat::Float32 : PixelFormat::UInt8;
}

unsigned quantize(float v, PixelFormat format) {
    const float scale = format == PixelFormat::UInt16 ? 65535.0f : 255.0f;
    if (!(v > 0.0f)) return 0;  // also maps NaN to 0
    if (v >= 1.0f) return static_cast<unsigned>(scale);
    return static_cast<unsigned>(std::lround(v * scale));
}

Image readImage(const std::filesystem::path& path) {
    Image image;
    if (std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb")); file && hasPngSignature(file.get()))
        if (readPlainPng(file.get(), image)) return image;
    return readImageWithOpenImageIO(path);
}

Image readImageWithOpenImageIO(const std::filesystem::path& path) {
    checkHeaderBeforeDecoding(path);
    Image image;
    std::string error;
    if (!backend().read(path.c_str(), &image, &error)) fail(path, error);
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
    const Backend& b = backend();  // fails before a temporary file exists
    std::vector<std::uint8_t> bytes;
    std::vector<std::uint16_t> shorts;
    const void* pixels = image.pixels.data();
    if (format == PixelFormat::UInt16) {
        shorts.resize(image.pixels.size());
        for (std::size_t i = 0; i < shorts.size(); ++i) shorts[i] = static_cast<std::uint16_t>(quantize(image.pixels[i], format));
        pixels = shorts.data();
    } else if (format == PixelFormat::UInt8) {
        bytes.resize(image.pixels.size());
        for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(quantize(image.pixels[i], format));
        pixels = bytes.data();
    }
    writeAtomically(path, [&](const std::filesystem::path& tmp) {
        std::string error;
        if (!b.write(tmp.c_str(), image.width, image.height, image.channels, static_cast<int>(format), pixels, &error))
            fail(path, error);
    });
}

}  // namespace nm
