// Inputs the fuzzers (fuzz/, scripts/fuzz.sh) found, reduced to what triggered each bug, so the
// fixes stay fixed in the normal build.
#include <bit>
#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/tangent_frames.h"
#include "io/image.h"
#include "support/test_data.h"

namespace {

float bits(std::uint32_t b) { return std::bit_cast<float>(b); }

void writeBytes(const std::filesystem::path& p, const std::vector<unsigned char>& bytes) {
    std::ofstream(p, std::ios::binary)
        .write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

void put32(std::vector<unsigned char>& b, std::size_t at, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) b[at + i] = static_cast<unsigned char>(v >> (8 * i));
}

// A 54-byte BMP header (24-bit, uncompressed) claiming width x height, followed by `dataBytes` bytes.
std::vector<unsigned char> bmpHeader(std::uint32_t width, std::uint32_t height, std::size_t dataBytes) {
    std::vector<unsigned char> b(54 + dataBytes, 0x80);
    b[0] = 'B', b[1] = 'M';
    put32(b, 2, static_cast<std::uint32_t>(b.size()));
    put32(b, 6, 0);
    put32(b, 10, 54);
    put32(b, 14, 40);  // BITMAPINFOHEADER
    put32(b, 18, width);
    put32(b, 22, height);
    b[26] = 1, b[27] = 0;   // planes
    b[28] = 24, b[29] = 0;  // bits per pixel
    for (std::size_t i = 30; i < 54; ++i) b[i] = 0;
    return b;
}

// An 18-byte TGA header (uncompressed 24-bit, top row first) claiming width x height, then
// `dataBytes` bytes.
std::vector<unsigned char> tgaHeader(std::uint16_t width, std::uint16_t height, std::size_t dataBytes) {
    std::vector<unsigned char> b(18 + dataBytes, 0x80);
    std::fill(b.begin(), b.begin() + 18, 0);
    b[2] = 2;  // true colour, uncompressed
    b[12] = width & 0xFF, b[13] = width >> 8;
    b[14] = height & 0xFF, b[15] = height >> 8;
    b[16] = 24;
    b[17] = 0x20;
    return b;
}

}  // namespace

// fuzz_nmf: a sliver triangle whose corner at the far vertex has an angle of ~1e-81 radians. The
// vertex's angle-weighted tangent and bitangent sums were ~1e-161 per component, so squaring them
// for the length underflowed into denormals and the "unit" tangent came out with length 0.9998.
TEST(FuzzRegression, TangentFrameOfATinyWeightedSumIsUnit) {
    nm::Mesh m;
    m.positions = {{0, 0, 0}, {bits(0xfdffffc1), bits(0xbf), bits(0xbf)}, {bits(0x3f), bits(0x3f), bits(0xbf)}};
    m.normals = {{bits(0x3f), bits(0x3f), bits(0x8000003f)}, {bits(0x3f), 0.0f, -0.0f}, {bits(0x3f), 0.0f, -0.0f}};
    m.uvs = {{bits(0x3f), 0.0f}, {0.0f, 0.0f}, {bits(0x80003a00), bits(0x3f)}};
    m.indices = {0, 1, 2};
    nm::computeTangentFrames(m);
    ASSERT_EQ(m.tangents.size(), m.vertexCount());
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const glm::dvec3 t(m.tangents[v]), b(m.bitangents[v]);
        const glm::dvec3 n = glm::normalize(glm::dvec3(m.normals[v]) * 1e43);  // exact direction of a denormal
        EXPECT_NEAR(glm::length(t), 1.0, 1e-6) << "vertex " << v;
        EXPECT_NEAR(glm::length(b), 1.0, 1e-6) << "vertex " << v;
        EXPECT_NEAR(glm::dot(t, n), 0.0, 1e-6) << "vertex " << v;
    }
}

// fuzz_image: a header claiming far more pixels than the file holds must be refused with nm::Error
// before anything is allocated (60000 x 60000 x 3 floats would be 40 GiB). First found as a BMP.
TEST(FuzzRegression, ImageHeaderClaimingGigabytesIsRefused) {
    const auto path = nm::test::scratchDir() / "huge.tga";
    writeBytes(path, tgaHeader(60000, 60000, 24));
    try {
        nm::readImage(path);
        FAIL() << "no error";
    } catch (const nm::Error& e) {
        EXPECT_NE(std::string(e.what()).find("claims 60000x60000x3 values"), std::string::npos) << e.what();
    }
}

// fuzz_image: a wide, short, truncated image. As an 8388611 x 2 BMP in 79 bytes, asking OpenImageIO
// to convert while reading made it allocate a 6 GiB scanline buffer (256 rows of 25 MB); pixels are
// now read in the file's own type into the image itself, and the missing data is an nm::Error.
TEST(FuzzRegression, WideTruncatedImageIsAnErrorNotAnAllocation) {
    const auto path = nm::test::scratchDir() / "wide.tga";
    writeBytes(path, tgaHeader(65535, 2, 25));
    EXPECT_THROW(nm::readImage(path), nm::Error);
}

namespace {

// An OpenEXR file's start: magic, version 2 (scanline, single part), then the given attribute bytes.
std::vector<unsigned char> exrStart() { return {0x76, 0x2f, 0x31, 0x01, 2, 0, 0, 0}; }

void appendAttribute(std::vector<unsigned char>& b, const std::string& name, const std::string& type,
                     std::uint32_t claimedSize, const std::vector<unsigned char>& value) {
    b.insert(b.end(), name.begin(), name.end());
    b.push_back(0);
    b.insert(b.end(), type.begin(), type.end());
    b.push_back(0);
    const std::size_t at = b.size();
    b.resize(at + 4);
    put32(b, at, claimedSize);
    b.insert(b.end(), value.begin(), value.end());
}

std::vector<unsigned char> box2i(std::int32_t xMin, std::int32_t yMin, std::int32_t xMax, std::int32_t yMax) {
    std::vector<unsigned char> v(16);
    put32(v, 0, static_cast<std::uint32_t>(xMin));
    put32(v, 4, static_cast<std::uint32_t>(yMin));
    put32(v, 8, static_cast<std::uint32_t>(xMax));
    put32(v, 12, static_cast<std::uint32_t>(yMax));
    return v;
}

std::string readImageError(const std::filesystem::path& path) {
    try {
        nm::readImage(path);
    } catch (const nm::Error& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace

// fuzz_image: a 23-byte file with the OpenEXR magic whose string attribute claims 1.9 GB. OpenEXR 3.1
// allocated and cleared the claimed size before noticing the end of the file (60 ms per input, which
// held the fuzzer to 17 inputs a second); the header check refuses it from the bytes, whatever the
// file is called.
TEST(FuzzRegression, ExrAttributeClaimingGigabytesIsRefusedBeforeDecoding) {
    auto bytes = exrStart();
    appendAttribute(bytes, "owner", "string", 1953720595u, {'a', 'b'});
    const auto path = nm::test::scratchDir() / "claims.tif";
    writeBytes(path, bytes);
    const std::string error = readImageError(path);
    EXPECT_NE(error.find("claims.tif: byte offset 21: OpenEXR attribute 'owner' claims 1953720595 bytes, but 2 bytes"),
              std::string::npos)
        << error;
}

TEST(FuzzRegression, ExrDataWindowLargerThanTheLimitIsRefused) {
    auto bytes = exrStart();
    appendAttribute(bytes, "dataWindow", "box2i", 16, box2i(0, 0, 1 << 20, 1 << 20));
    bytes.push_back(0);
    bytes.resize(bytes.size() + 64, 0);
    const auto path = nm::test::scratchDir() / "window.exr";
    writeBytes(path, bytes);
    const std::string error = readImageError(path);
    EXPECT_NE(error.find("the OpenEXR data window is 1048577x1048577"), std::string::npos) << error;
}

TEST(FuzzRegression, ExrShorterThanItsOffsetTableIsRefused) {
    auto bytes = exrStart();
    appendAttribute(bytes, "dataWindow", "box2i", 16, box2i(0, 0, 9, 4095));  // 16 chunks of 256 lines at least
    bytes.push_back(0);
    bytes.resize(bytes.size() + 100, 0);
    const auto path = nm::test::scratchDir() / "short.exr";
    writeBytes(path, bytes);
    const std::string error = readImageError(path);
    EXPECT_NE(error.find("ends before its chunk offset table (128 bytes or more were expected, 100 are left)"),
              std::string::npos)
        << error;
}

// The check must pass every EXR the project writes, and refuse each truncation of one cleanly.
TEST(FuzzRegression, ExrHeaderCheckAcceptsRealFilesAndRefusesTheirTruncations) {
    nm::Image image(37, 21, 3);
    for (std::size_t i = 0; i < image.pixels.size(); ++i) image.pixels[i] = static_cast<float>(i % 97) / 97.0f;
    const auto path = nm::test::scratchDir() / "real.exr";
    nm::writeImage(path, image, nm::PixelFormat::Float32);
    const nm::Image back = nm::readImage(path);
    ASSERT_EQ(back.pixels.size(), image.pixels.size());
    for (std::size_t i = 0; i < image.pixels.size(); ++i) ASSERT_EQ(back.pixels[i], image.pixels[i]) << i;

    std::ifstream in(path, std::ios::binary);
    const std::vector<unsigned char> whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const auto cut = nm::test::scratchDir() / "cut.exr";
    for (std::size_t size = 4; size < whole.size(); size += 7) {
        writeBytes(cut, std::vector<unsigned char>(whole.begin(), whole.begin() + static_cast<std::ptrdiff_t>(size)));
        EXPECT_THROW(nm::readImage(cut), nm::Error) << "truncated to " << size << " of " << whole.size() << " bytes";
    }
}

// fuzz_image: an EXR whose header names dataWindow twice, the first one 7.5 million pixels wide and
// 2 rows tall (15M pixels, under the value limit): OpenImageIO allocated 7.6 GB to decode its first
// 256 rows. Every data window is checked, and no side may exceed kMaxImageSide.
TEST(FuzzRegression, ExrRepeatedDataWindowMustAllBeWithinTheSideLimit) {
    auto bytes = exrStart();
    appendAttribute(bytes, "dataWindow", "box2i", 16, box2i(0, 0, 7496960, 1));
    appendAttribute(bytes, "dataWindow", "box2i", 16, box2i(0, 0, 1, 1));
    bytes.push_back(0);
    bytes.resize(bytes.size() + 64, 0);
    const auto path = nm::test::scratchDir() / "twice.exr";
    writeBytes(path, bytes);
    const std::string error = readImageError(path);
    EXPECT_NE(error.find("twice.exr: byte offset 25: the OpenEXR data window is 7496961x2"), std::string::npos) << error;
    EXPECT_NE(error.find("at most 65536 a side"), std::string::npos) << error;
}

namespace {

// A little-endian TIFF, 8 bits a sample, uncompressed, tiled: `tiles` holds each tile's bytes in
// row-major tile order (tile size `tileSide`; a tile's byte count is what `tiles` gives it). Grey
// unless `cmyk` (4 samples, photometric "separated").
std::vector<unsigned char> tiledTiff(std::uint32_t width, std::uint32_t height, std::uint32_t tileSide,
                                     const std::vector<std::vector<unsigned char>>& tiles, bool cmyk = false) {
    struct Entry {
        std::uint16_t tag, type;
        std::uint32_t count, value;
    };
    constexpr std::uint16_t kShort = 3, kLong = 4;
    const auto tileCount = static_cast<std::uint32_t>(tiles.size());
    const std::size_t entryCount = 11, ifd = 8, offsets = ifd + 2 + 12 * entryCount + 4;
    const std::size_t counts = offsets + 4 * tileCount, data = counts + 4 * tileCount;
    const bool inline1 = tileCount == 1;  // one value sits in the entry itself
    const Entry entries[entryCount] = {
        {256, kLong, 1, width}, {257, kLong, 1, height}, {258, kShort, 1, 8}, {259, kShort, 1, 1},
        {262, kShort, 1, cmyk ? 5u : 1u}, {277, kShort, 1, cmyk ? 4u : 1u}, {284, kShort, 1, 1}, {322, kLong, 1, tileSide},
        {323, kLong, 1, tileSide}, {324, kLong, tileCount, inline1 ? static_cast<std::uint32_t>(data) : static_cast<std::uint32_t>(offsets)},
        {325, kLong, tileCount, inline1 ? static_cast<std::uint32_t>(tiles[0].size()) : static_cast<std::uint32_t>(counts)}};
    std::vector<unsigned char> bytes(data, 0);
    bytes[0] = bytes[1] = 'I';
    bytes[2] = 42;
    put32(bytes, 4, static_cast<std::uint32_t>(ifd));
    bytes[ifd] = static_cast<unsigned char>(entryCount);
    for (std::size_t i = 0; i < entryCount; ++i) {
        const std::size_t at = ifd + 2 + 12 * i;
        bytes[at] = entries[i].tag & 0xFF;
        bytes[at + 1] = entries[i].tag >> 8;
        bytes[at + 2] = static_cast<unsigned char>(entries[i].type);
        put32(bytes, at + 4, entries[i].count);
        put32(bytes, at + 8, entries[i].value);
    }
    std::size_t at = data;
    for (std::uint32_t t = 0; t < tileCount; ++t) {
        if (!inline1) {
            put32(bytes, offsets + 4 * t, static_cast<std::uint32_t>(at));
            put32(bytes, counts + 4 * t, static_cast<std::uint32_t>(tiles[t].size()));
        }
        bytes.insert(bytes.end(), tiles[t].begin(), tiles[t].end());
        at += tiles[t].size();
    }
    return bytes;
}

}  // namespace

// fuzz_image: a 1x1 tiled TIFF whose tiles claim 32768x32768 pixels. The image is within every
// limit, but OpenImageIO decodes a tile into a buffer of the tile's size (the fuzzer's input asked
// for 103 GB): tiles are held to the image limits too, before any pixel is read.
TEST(FuzzRegression, TiffTilesLargerThanTheLimitAreRefused) {
    const auto path = nm::test::scratchDir() / "big-tiles.tif";
    writeBytes(path, tiledTiff(1, 1, 32768, {{0}}));
    const std::string error = readImageError(path);
    EXPECT_NE(error.find("big-tiles.tif: each tile claims 32768x32768x1 values, more than the 268435456 nmkit reads"),
              std::string::npos)
        << error;
}

// fuzz_image: a valid 37x21 TIFF in 16x16 tiles (so the last column and row of tiles hang over the
// edge). OpenImageIO's read_native_tiles wrote the whole overhanging tiles into the image-sized
// buffer, past its end (the fuzzer saw the heap corrupted; valgrind showed the write). Every pixel
// must come back exactly, and nothing else be written (the sanitizer build checks that).
TEST(FuzzRegression, TiledImagesNotAMultipleOfTheTileSizeReadExactly) {
    const int width = 37, height = 21, side = 16, across = 3, down = 2;
    const auto value = [](int x, int y) { return static_cast<unsigned char>((x * 7 + y * 13) % 251); };
    std::vector<std::vector<unsigned char>> tiles;
    for (int ty = 0; ty < down; ++ty)
        for (int tx = 0; tx < across; ++tx) {
            std::vector<unsigned char> tile(side * side, 0);
            for (int y = 0; y < side; ++y)
                for (int x = 0; x < side; ++x) tile[y * side + x] = value(tx * side + x, ty * side + y);
            tiles.push_back(tile);
        }
    const auto path = nm::test::scratchDir() / "tiled.tif";
    writeBytes(path, tiledTiff(width, height, side, tiles));
    const nm::Image image = nm::readImage(path);
    ASSERT_EQ(image.width, width);
    ASSERT_EQ(image.height, height);
    ASSERT_EQ(image.channels, 1);
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x)
            ASSERT_EQ(image.at(x, y)[0], static_cast<float>(value(x, y)) * (1.0f / 255.0f)) << x << "," << y;
}

// OpenImageIO 2.4 converts CMYK TIFFs to RGB with buffers sized for the wrong channel count
// (valgrind: heap writes past the end for tiled 16-bit ones): refused after the header is read.
TEST(FuzzRegression, CmykTiffIsRefused) {
    const auto path = nm::test::scratchDir() / "cmyk.tif";
    writeBytes(path, tiledTiff(5, 3, 16, {std::vector<unsigned char>(16 * 16 * 4, 0x40)}, true));
    EXPECT_EQ(readImageError(path),
              path.string() + ": CMYK TIFFs are not supported (a grey, RGB or RGBA image was expected)");
}

// fuzz_image: a 162-byte top-down BMP (3 x 2560) claiming RLE4 compression on 24-bit pixels made
// OpenImageIO 2.4's BMP reader crash, and other RLE BMPs corrupted the heap (its RLE decoder writes
// three channels whatever the image has, OpenImageIO issue #5158). BMP is not a format nmkit reads:
// refused by name before OpenImageIO opens it, like every other format outside the list.
TEST(FuzzRegression, BmpIsRefusedBeforeOpenImageIOSeesIt) {
    auto rle = bmpHeader(3, static_cast<std::uint32_t>(-2560), 108);
    rle[30] = 2;  // BI_RLE4
    for (const auto& [name, bytes] : {std::pair{"rle.bmp", rle}, std::pair{"plain.bmp", bmpHeader(3, 2, 18)}}) {
        const auto path = nm::test::scratchDir() / name;
        writeBytes(path, bytes);
        EXPECT_EQ(readImageError(path), path.string() + ": not an image nmkit reads: .png, .tga, .exr, .tif, .tiff, "
                                                        ".jpg, .jpeg or .hdr was expected");
    }
}

// fuzz_image: a 180-byte zip-compressed 3 x 882 TIFF claiming "min is white" on RGB (32 rows a strip).
// OpenImageIO 2.4 inverted values past the end of the pixel buffer (the fuzzer saw the heap corrupted;
// the guard band after the buffer caught the write). Min-is-white is for grey images: refused.
TEST(FuzzRegression, MinIsWhiteRgbTiffIsRefused) {
    const std::vector<unsigned char> bytes = {
        0x49, 0x49, 0x2a, 0x00, 0x08, 0x00, 0x00, 0x00, 0x0e, 0x00, 0x00, 0x01, 0x03, 0x00, 0x01, 0x00,
        0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x01, 0x01, 0x03, 0x00, 0x01, 0x00, 0x00, 0x00, 0x72, 0x03,
        0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0xb6, 0x00, 0x00, 0x00, 0x03, 0x01,
        0x03, 0x00, 0x01, 0x00, 0x00, 0x00, 0x08, 0x00, 0x00, 0x00, 0x06, 0x01, 0x03, 0x00, 0x01, 0x00,
        0x00, 0x00, 0x00, 0x00, 0x89, 0xff, 0x11, 0x01, 0x04, 0x00, 0x01, 0x00, 0x00, 0x00, 0xd6, 0x00,
        0x00, 0x00, 0x12, 0x01, 0x03, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x15, 0x01,
        0x03, 0x00, 0x01, 0x00, 0x00, 0x00, 0x03, 0x00, 0x00, 0x00, 0x16, 0x01, 0x03, 0x00, 0x01, 0x00,
        0x00, 0x00, 0x20, 0x00, 0x00, 0x00, 0x17, 0x01, 0x04, 0x00, 0x01, 0x00, 0x00, 0x00, 0x2d, 0x00,
        0xff, 0xff, 0xff, 0xff, 0xff, 0x76, 0x00, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff,
        0xff, 0x10, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0xff, 0xff, 0x7f, 0xb5, 0xd6, 0x2a, 0x2d,
        0x46, 0x86, 0x55, 0x5a, 0xab, 0x81, 0x8c, 0x0c, 0x40, 0xd6, 0x2a, 0x84, 0xd8, 0x6a, 0x2d, 0x00,
        0x2f, 0x61, 0x14, 0x46,
    };
    const auto path = nm::test::scratchDir() / "min-is-white.tif";
    writeBytes(path, bytes);
    EXPECT_EQ(readImageError(path),
              path.string() + ": a min-is-white TIFF must be grey (1 channel, or 2 with alpha), not 3 channels");
}
