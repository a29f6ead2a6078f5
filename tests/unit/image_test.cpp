// The image layer decodes plain PNGs with libpng itself (so the viewer starts without loading
// OpenImageIO): every PNG kind must read to exactly the values OpenImageIO gives, whichever path
// takes it, and PNGs libpng rejects must fail as OpenImageIO reports them.
#include <png.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "core/error.h"
#include "io/image.h"
#include "support/test_data.h"

namespace {

struct PngKind {
    const char* name;
    int colorType;
    int bitDepth;
    bool interlaced = false;
    bool transparency = false;  // a tRNS chunk
};

// Channels libpng stores per pixel for a colour type (palette: one index).
int storedChannels(int colorType) {
    switch (colorType) {
        case PNG_COLOR_TYPE_GRAY: return 1;
        case PNG_COLOR_TYPE_GRAY_ALPHA: return 2;
        case PNG_COLOR_TYPE_RGB: return 3;
        case PNG_COLOR_TYPE_RGB_ALPHA: return 4;
        default: return 1;
    }
}

// A 7x5 image (odd, so interlacing passes are uneven) whose samples run through the bit depth's
// whole range, written with libpng directly so every kind can be made.
void writePng(const std::filesystem::path& path, const PngKind& kind) {
    const int w = 7, h = 5, c = storedChannels(kind.colorType);
    std::FILE* file = std::fopen(path.c_str(), "wb");
    ASSERT_NE(file, nullptr);
    // A libpng error here is a bug in this writer: stop at once rather than longjmp.
    png_structp png = png_create_write_struct(
        PNG_LIBPNG_VER_STRING, nullptr,
        [](png_structp, png_const_charp message) {
            std::fprintf(stderr, "writePng: libpng: %s\n", message);
            std::abort();
        },
        nullptr);
    png_infop info = png_create_info_struct(png);
    png_init_io(png, file);
    png_set_IHDR(png, info, w, h, kind.bitDepth, kind.colorType,
                 kind.interlaced ? PNG_INTERLACE_ADAM7 : PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_color palette[16];
    if (kind.colorType == PNG_COLOR_TYPE_PALETTE) {
        for (int i = 0; i < 16; ++i)
            palette[i] = {static_cast<png_byte>(i * 17), static_cast<png_byte>(255 - i * 13), static_cast<png_byte>(i * 5)};
        png_set_PLTE(png, info, palette, 16);
    }
    png_byte alphas[16];
    png_color_16 key{};
    if (kind.transparency) {
        for (int i = 0; i < 16; ++i) alphas[i] = static_cast<png_byte>(i * 16);
        key.gray = 3;
        key.red = 3;
        key.green = 4;
        key.blue = 5;
        png_set_tRNS(png, info, alphas, kind.colorType == PNG_COLOR_TYPE_PALETTE ? 16 : 0, &key);
    }
    png_write_info(png, info);
    const int maxValue = kind.colorType == PNG_COLOR_TYPE_PALETTE ? 15 : (1 << kind.bitDepth) - 1;
    const int bytesPerSample = kind.bitDepth == 16 ? 2 : 1;
    const std::size_t rowBytes = kind.bitDepth < 8 ? (w * kind.bitDepth + 7) / 8 : static_cast<std::size_t>(w) * c * bytesPerSample;
    std::vector<std::vector<png_byte>> rows(h, std::vector<png_byte>(rowBytes, 0));
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int k = 0; k < c; ++k) {
                const int i = (y * w + x) * c + k;
                const unsigned v = static_cast<unsigned>((i * 2654435761u) % (maxValue + 1u));
                if (kind.bitDepth == 16) {
                    rows[y][(x * c + k) * 2] = static_cast<png_byte>(v >> 8);
                    rows[y][(x * c + k) * 2 + 1] = static_cast<png_byte>(v & 255);
                } else if (kind.bitDepth == 8) {
                    rows[y][x * c + k] = static_cast<png_byte>(v);
                } else {
                    const int bit = x * kind.bitDepth;
                    rows[y][bit / 8] |= static_cast<png_byte>(v << (8 - kind.bitDepth - bit % 8));
                }
            }
    std::vector<png_bytep> pointers;
    for (auto& r : rows) pointers.push_back(r.data());
    png_write_image(png, pointers.data());
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
}

void expectIdentical(const nm::Image& a, const nm::Image& b, const std::string& what) {
    ASSERT_EQ(a.width, b.width) << what;
    ASSERT_EQ(a.height, b.height) << what;
    ASSERT_EQ(a.channels, b.channels) << what;
    ASSERT_EQ(a.pixels.size(), b.pixels.size()) << what;
    for (std::size_t i = 0; i < a.pixels.size(); ++i) ASSERT_EQ(a.pixels[i], b.pixels[i]) << what << " value " << i;
}

TEST(Image, EveryPngKindReadsExactlyAsOpenImageIOReadsIt) {
    const auto dir = nm::test::scratchDir();
    const PngKind kinds[] = {
        // libpng's own path
        {"grey8", PNG_COLOR_TYPE_GRAY, 8},
        {"grey16", PNG_COLOR_TYPE_GRAY, 16},
        {"greyalpha8", PNG_COLOR_TYPE_GRAY_ALPHA, 8},
        {"greyalpha16", PNG_COLOR_TYPE_GRAY_ALPHA, 16},
        {"rgb8", PNG_COLOR_TYPE_RGB, 8},
        {"rgb16", PNG_COLOR_TYPE_RGB, 16},
        {"rgba8", PNG_COLOR_TYPE_RGB_ALPHA, 8},
        {"rgba16", PNG_COLOR_TYPE_RGB_ALPHA, 16},
        {"rgb8-interlaced", PNG_COLOR_TYPE_RGB, 8, true},
        {"rgba16-interlaced", PNG_COLOR_TYPE_RGB_ALPHA, 16, true},
        // OpenImageIO's
        {"palette", PNG_COLOR_TYPE_PALETTE, 8},
        {"palette-alpha", PNG_COLOR_TYPE_PALETTE, 8, false, true},
        {"palette4", PNG_COLOR_TYPE_PALETTE, 4},
        {"grey1", PNG_COLOR_TYPE_GRAY, 1},
        {"grey4", PNG_COLOR_TYPE_GRAY, 4},
        {"grey8-key", PNG_COLOR_TYPE_GRAY, 8, false, true},
        {"rgb8-key", PNG_COLOR_TYPE_RGB, 8, false, true},
    };
    for (const auto& kind : kinds) {
        const auto path = dir / fmt::format("{}.png", kind.name);
        writePng(path, kind);
        const nm::Image ours = nm::readImage(path), theirs = nm::readImageWithOpenImageIO(path);
        expectIdentical(ours, theirs, kind.name);
        EXPECT_GT(ours.width, 0) << kind.name;
    }
    // The samples really span the range (so the comparison is not of zeros): 16-bit keeps 16 bits.
    const nm::Image rgb16 = nm::readImage(dir / "rgb16.png");
    ASSERT_EQ(rgb16.channels, 3);
    EXPECT_NE(nm::quantize(rgb16.pixels[1], nm::PixelFormat::UInt16) % 257, 0u);
}

TEST(Image, PngsWrittenByTheLayerReadBackIdenticallyBothWays) {
    const auto dir = nm::test::scratchDir();
    for (int channels = 1; channels <= 4; ++channels) {
        nm::Image image(9, 4, channels);
        for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<float>((i * 37) % 101) / 100.0f;
        for (auto format : {nm::PixelFormat::UInt8, nm::PixelFormat::UInt16}) {
            const auto path = dir / fmt::format("layer{}-{}.png", channels, format == nm::PixelFormat::UInt8 ? 8 : 16);
            nm::writeImage(path, image, format);
            expectIdentical(nm::readImage(path), nm::readImageWithOpenImageIO(path), path.filename().string());
        }
    }
}

TEST(Image, TruncatedAndMisnamedPngsFailOrReadAsOpenImageIOSays) {
    const auto dir = nm::test::scratchDir();
    const auto whole = dir / "whole.png";
    writePng(whole, {"rgb8", PNG_COLOR_TYPE_RGB, 8});
    std::vector<char> bytes(static_cast<std::size_t>(std::filesystem::file_size(whole)));
    {
        std::FILE* f = std::fopen(whole.c_str(), "rb");
        ASSERT_EQ(std::fread(bytes.data(), 1, bytes.size(), f), bytes.size());
        std::fclose(f);
    }
    // Cut inside the pixel data: libpng stops, OpenImageIO's error is the one reported.
    const auto cut = dir / "cut.png";
    {
        std::FILE* f = std::fopen(cut.c_str(), "wb");
        std::fwrite(bytes.data(), 1, bytes.size() - 20, f);
        std::fclose(f);
    }
    EXPECT_THROW(nm::readImage(cut), nm::Error);
    EXPECT_THROW(nm::readImageWithOpenImageIO(cut), nm::Error);
    // A PNG under another extension is still a PNG, read the same both ways.
    const auto misnamed = dir / "png-inside.tga";
    std::filesystem::copy_file(whole, misnamed);
    expectIdentical(nm::readImage(misnamed), nm::readImageWithOpenImageIO(misnamed), "misnamed");
}

}  // namespace
