// The image layer's entry points. Files go through OpenImageIO, loaded on first use from the module
// built from io/image_oiio.cpp (io/image_backend.h says why), except PNGs: libpng decodes every
// PNG here (whatever its extension) to exactly the values OpenImageIO gives, and encodes 8- and
// 16-bit PNGs here as OpenImageIO wrote them (tests/unit/image_test.cpp compares both), so the
// viewer, its screenshots, `nmkit render` and PNG bakes never load OpenImageIO at all. A PNG libpng
// rejects is reported with libpng's reason: OpenImageIO would only run libpng on it again.
#include "io/image.h"

#include <dlfcn.h>
#include <png.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cerrno>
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

#include <fmt/format.h>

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

const Backend& loadedBackend() {
    static const Backend b = loadBackend();  // thread-safe, once
    return b;
}

// The back end, or an error naming the image it was needed for.
const Backend& backend(const std::filesystem::path& image) {
    try {
        return loadedBackend();
    } catch (const Error& e) {
        fail(image, e.what());
    }
}

struct FileCloser {
    void operator()(std::FILE* f) const { std::fclose(f); }
};

// libpng reports errors through one handler shared by reading and writing: it keeps the message
// for the caller to report and longjmps back to the caller's setjmp. Warnings (e.g. about an sRGB profile) are dropped.
struct PngError {
    char message[256] = "unknown libpng error";
};

[[noreturn]] void onPngError(png_structp png, png_const_charp message) {
    if (auto* error = static_cast<PngError*>(png_get_error_ptr(png)); error && message)
        std::snprintf(error->message, sizeof error->message, "%s", message);
    png_longjmp(png, 1);
}

void onPngWarning(png_structp, png_const_charp) {}

// Owns a libpng read or write struct and its info struct; declared before setjmp, so a longjmp
// leaves it alive and it frees both on every way out.
class PngStructs {
public:
    enum class Direction { Read, Write };
    PngStructs(Direction direction, PngError* error) : direction_(direction) {
        png_ = direction == Direction::Read
                   ? png_create_read_struct(PNG_LIBPNG_VER_STRING, error, onPngError, onPngWarning)
                   : png_create_write_struct(PNG_LIBPNG_VER_STRING, error, onPngError, onPngWarning);
        if (png_) info_ = png_create_info_struct(png_);
    }
    ~PngStructs() {
        if (!png_) return;
        if (direction_ == Direction::Read)
            png_destroy_read_struct(&png_, info_ ? &info_ : nullptr, nullptr);
        else
            png_destroy_write_struct(&png_, info_ ? &info_ : nullptr);
    }
    PngStructs(const PngStructs&) = delete;
    PngStructs& operator=(const PngStructs&) = delete;

    bool valid() const { return png_ && info_; }
    png_structp png() const { return png_; }
    png_infop info() const { return info_; }

private:
    Direction direction_;
    png_structp png_ = nullptr;
    png_infop info_ = nullptr;
};

// Decodes any PNG as OpenImageIO does: palette -> RGB, 1/2/4-bit grey -> 8 bits, a tRNS chunk ->
// an alpha channel, 16 bits kept. Throws nm::Error naming `path` on a libpng error or a size over
// `limits` (checked before anything is allocated). Every object with a destructor is declared before
// setjmp, so libpng's longjmp skips no destructor.
Image readPng(std::FILE* file, const std::filesystem::path& path, const ImageLimits& limits) {
    PngError error;
    PngStructs structs(PngStructs::Direction::Read, &error);
    std::vector<png_bytep> rows;
    std::string refusal;
    Image image;
    if (!structs.valid()) fail(path, "cannot set up libpng to read the image");
    png_structp png = structs.png();
    png_infop info = structs.info();
    volatile bool pixelsRead = false;
    if (setjmp(png_jmpbuf(png)) == 0) {
        png_init_io(png, file);
        png_read_info(png, info);
        png_set_expand(png);
        if (png_get_bit_depth(png, info) == 16 && std::endian::native == std::endian::little)
            png_set_swap(png);  // big-endian in the file
        png_set_interlace_handling(png);
        png_read_update_info(png, info);
        const png_uint_32 width = png_get_image_width(png, info), height = png_get_image_height(png, info);
        const int channels = png_get_channels(png, info), bitDepth = png_get_bit_depth(png, info);
        refusal = image_backend::oversizeReason("the image", width, height, static_cast<std::uint64_t>(channels), limits);
        if (refusal.empty()) {
            image = Image(static_cast<int>(width), static_cast<int>(height), channels);
            // Decoded into the float buffer's storage (as many bytes or fewer), then widened in
            // place from the end, so no second full-size buffer is needed.
            auto* bytes = reinterpret_cast<png_bytep>(image.pixels.data());
            const std::size_t rowBytes = static_cast<std::size_t>(width) * channels * (bitDepth == 16 ? 2 : 1);
            // The rows are decoded into this buffer: libpng must agree on their size.
            if (bitDepth < 8 || png_get_rowbytes(png, info) != rowBytes) png_error(png, "unexpected row size");
            rows.resize(height);
            for (png_uint_32 y = 0; y < height; ++y) rows[y] = bytes + y * rowBytes;
            png_read_image(png, rows.data());
            pixelsRead = true;
            // What follows the pixels (text, time) is not needed: an error there keeps the image.
            png_read_end(png, nullptr);
        }
    }
    if (!refusal.empty()) fail(path, refusal);
    if (!pixelsRead) fail(path, fmt::format("cannot decode the PNG: {}", error.message));
    // As OpenImageIO converts: value times (1 / max), in float.
    const auto* bytes = reinterpret_cast<const png_byte*>(image.pixels.data());
    const std::size_t n = image.pixels.size();
    if (png_get_bit_depth(png, info) == 8) {
        const float scale = 1.0f / 255.0f;
        for (std::size_t i = n; i-- > 0;) image.pixels[i] = static_cast<float>(bytes[i]) * scale;
    } else {
        const float scale = 1.0f / 65535.0f;
        for (std::size_t i = n; i-- > 0;) {
            std::uint16_t v;
            std::memcpy(&v, bytes + 2 * i, sizeof v);
            image.pixels[i] = static_cast<float>(v) * scale;
        }
    }
    return image;
}

// Encodes quantised samples (uint8, or uint16 in host order) as a plain PNG: grey, grey+alpha, RGB
// or RGBA by channel count, non-interlaced, no other chunks. Returns false with libpng's message in
// `message`. Objects with destructors come before setjmp.
// Compression: OpenImageIO's settings (zlib level 6, Z_DEFAULT_STRATEGY, libpng's adaptive per-row
// filter), which give the very IDAT bytes it wrote, so files keep their size and deflate time;
// libpng's own default strategy (Z_FILTERED) made renders ~4% larger. Z_RLE deflates 5-8x faster
// and made 1024^2 bunny normal maps 0.2-4% smaller, but smooth maps and renders 13-18% larger.
constexpr int kPngZlibLevel = 6;

bool writePlainPng(std::FILE* file, int width, int height, int channels, int bitDepth, const void* samples,
                   std::string& message) {
    PngError error;
    PngStructs structs(PngStructs::Direction::Write, &error);
    std::vector<png_bytep> rows;
    if (!structs.valid()) {
        message = "cannot set up libpng";
        return false;
    }
    png_structp png = structs.png();
    png_infop info = structs.info();
    static constexpr int kColorTypes[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                          PNG_COLOR_TYPE_RGB_ALPHA};
    const std::size_t rowBytes = static_cast<std::size_t>(width) * channels * (bitDepth == 16 ? 2 : 1);
    rows.resize(static_cast<std::size_t>(height));
    // libpng takes non-const rows but only reads them when writing.
    auto* bytes = static_cast<png_bytep>(const_cast<void*>(samples));
    for (int y = 0; y < height; ++y) rows[y] = bytes + y * rowBytes;
    if (setjmp(png_jmpbuf(png)) != 0) {
        message = error.message;
        return false;
    }
    png_init_io(png, file);
    png_set_compression_level(png, kPngZlibLevel);
    png_set_compression_strategy(png, Z_DEFAULT_STRATEGY);
    png_set_IHDR(png, info, static_cast<png_uint_32>(width), static_cast<png_uint_32>(height), bitDepth,
                 kColorTypes[channels - 1], PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_write_info(png, info);
    if (bitDepth == 16 && std::endian::native == std::endian::little) png_set_swap(png);  // big-endian in the file
    png_write_image(png, rows.data());
    png_write_end(png, nullptr);
    return true;
}

bool hasPngSignature(std::FILE* file) {
    png_byte signature[8];
    const bool png = std::fread(signature, 1, 8, file) == 8 && png_sig_cmp(signature, 0, 8) == 0;
    std::rewind(file);
    return png;
}

// OpenEXR trusts its header's sizes (see exr_header_check.h): check them first, whatever the extension,
// since OpenImageIO tries every reader on a file its extension's reader rejects.
void checkHeaderBeforeDecoding(const std::filesystem::path& path, const ImageLimits& limits) {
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
    checkExrHeader(prefix, fileSize, path, limits.maxValues, limits.maxSide);
}

}  // namespace

PixelFormat defaultFormatFor(const std::filesystem::path& path) {
    return lowerExtension(path) == ".exr" ? PixelFormat::Float32 : PixelFormat::UInt8;
}

bool isReadableImage(const std::filesystem::path& path) {
    static constexpr const char* kExtensions[] = {".png", ".tga", ".exr", ".tif", ".tiff", ".jpg", ".jpeg", ".hdr"};
    const std::string ext = lowerExtension(path);
    return std::any_of(std::begin(kExtensions), std::end(kExtensions), [&](const char* e) { return ext == e; });
}

Image readImage(const std::filesystem::path& path, const ImageLimits& limits) {
    if (std::unique_ptr<std::FILE, FileCloser> file(std::fopen(path.c_str(), "rb")); file && hasPngSignature(file.get()))
        return readPng(file.get(), path, limits);
    if (!isReadableImage(path))
        fail(path, "not an image nmkit reads: .png, .tga, .exr, .tif, .tiff, .jpg, .jpeg or .hdr was expected");
    return readImageWithOpenImageIO(path, limits);
}

Image readImageWithOpenImageIO(const std::filesystem::path& path, const ImageLimits& limits) {
    checkHeaderBeforeDecoding(path, limits);
    Image image;
    std::string error;
    if (!backend(path).read(path.c_str(), limits.maxValues, limits.maxSide, &image, &error)) fail(path, error);
    for (float v : image.pixels)
        if (!std::isfinite(v)) fail(path, "the image holds a NaN or infinite value");
    return image;
}

namespace {

void checkWritable(const std::filesystem::path& path, const Image& image, PixelFormat format) {
    if (image.width <= 0 || image.height <= 0 || image.channels <= 0 ||
        image.pixels.size() != static_cast<std::size_t>(image.width) * image.height * image.channels)
        fail(path, "refusing to write an image with an inconsistent size");
    const std::string ext = lowerExtension(path);
    if (format == PixelFormat::UInt16 && (ext == ".tga" || ext == ".jpg" || ext == ".jpeg"))
        fail(path, "this file format cannot store 16-bit pixels; use .png or .exr");
}

// The samples a file stores: rounded to nearest for 8- and 16-bit (nm::quantize), host order.
struct QuantisedPixels {
    std::vector<std::uint8_t> bytes;
    std::vector<std::uint16_t> shorts;
    const void* data = nullptr;
};

void quantiseInto(QuantisedPixels& out, const Image& image, PixelFormat format) {
    out.data = image.pixels.data();
    if (format == PixelFormat::UInt16) {
        out.shorts.resize(image.pixels.size());
        for (std::size_t i = 0; i < out.shorts.size(); ++i)
            out.shorts[i] = static_cast<std::uint16_t>(quantize(image.pixels[i], format));
        out.data = out.shorts.data();
    } else if (format == PixelFormat::UInt8) {
        out.bytes.resize(image.pixels.size());
        for (std::size_t i = 0; i < out.bytes.size(); ++i)
            out.bytes[i] = static_cast<std::uint8_t>(quantize(image.pixels[i], format));
        out.data = out.bytes.data();
    }
}

void writeThroughOpenImageIO(const std::filesystem::path& path, const Image& image, PixelFormat format) {
    const Backend& b = backend(path);  // fails before a temporary file exists
    QuantisedPixels pixels;
    quantiseInto(pixels, image, format);
    writeAtomically(path, [&](const std::filesystem::path& tmp) {
        std::string error;
        if (!b.write(tmp.c_str(), image.width, image.height, image.channels, static_cast<int>(format), pixels.data,
                     &error))
            fail(path, error);
    });
}

void writeThroughLibpng(const std::filesystem::path& path, const Image& image, PixelFormat format) {
    QuantisedPixels pixels;
    quantiseInto(pixels, image, format);
    writeAtomically(path, [&](const std::filesystem::path& tmp) {
        std::unique_ptr<std::FILE, FileCloser> file(std::fopen(tmp.c_str(), "wb"));
        if (!file) fail(path, fmt::format("cannot open the image for writing: {}", std::strerror(errno)));
        std::string error;
        if (!writePlainPng(file.get(), image.width, image.height, image.channels,
                           format == PixelFormat::UInt16 ? 16 : 8, pixels.data, error))
            fail(path, "cannot write the image: " + error);
        // Buffered bytes reach the disk (or fail, e.g. when it is full) only here.
        const bool flushed = std::fflush(file.get()) == 0 && !std::ferror(file.get());
        const int savedErrno = errno;
        if (std::fclose(file.release()) != 0 || !flushed)
            fail(path, fmt::format("cannot write the image: {}", std::strerror(flushed ? errno : savedErrno)));
    });
}

}  // namespace

void writeImage(const std::filesystem::path& path, const Image& image, PixelFormat format) {
    checkWritable(path, image, format);
    // PNG holds 8 and 16 bits; a float image for .png stays on OpenImageIO, which decides its depth.
    if (lowerExtension(path) == ".png" && image.channels <= 4 && format != PixelFormat::Float32)
        writeThroughLibpng(path, image, format);
    else
        writeThroughOpenImageIO(path, image, format);
}

void writeImageWithOpenImageIO(const std::filesystem::path& path, const Image& image, PixelFormat format) {
    checkWritable(path, image, format);
    writeThroughOpenImageIO(path, image, format);
}

}  // namespace nm
