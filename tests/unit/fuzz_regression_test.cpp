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

}  // namespace

// fuzz_nmf: a sliver triangle whose corner at the far vertex has an angle of ~1e-81 radians. The
// vertex's angle-weighted tangent and binormal sums were ~1e-161 per component, so squaring them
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
        const glm::dvec3 t(m.tangents[v]), b(m.binormals[v]);
        const glm::dvec3 n = glm::normalize(glm::dvec3(m.normals[v]) * 1e43);  // exact direction of a denormal
        EXPECT_NEAR(glm::length(t), 1.0, 1e-6) << "vertex " << v;
        EXPECT_NEAR(glm::length(b), 1.0, 1e-6) << "vertex " << v;
        EXPECT_NEAR(glm::dot(t, n), 0.0, 1e-6) << "vertex " << v;
    }
}

// fuzz_image: a BMP header claiming far more pixels than the file holds must be refused with
// nm::Error before anything is allocated (60000 x 60000 x 3 floats would be 40 GiB).
TEST(FuzzRegression, ImageHeaderClaimingGigabytesIsRefused) {
    const auto path = nm::test::scratchDir() / "huge.bmp";
    writeBytes(path, bmpHeader(60000, 60000, 24));
    try {
        nm::readImage(path);
        FAIL() << "no error";
    } catch (const nm::Error& e) {
        EXPECT_NE(std::string(e.what()).find("claims 60000x60000x3"), std::string::npos) << e.what();
    }
}

// fuzz_image: the fuzzer's own input, an 8388611 x 2 BMP in 79 bytes. Within the size limit, but
// asking OpenImageIO to convert while reading made it allocate a 6 GiB scanline buffer (256 rows of
// 25 MB); reading in the file's own type needs only the image itself, and the truncated data is an
// nm::Error.
TEST(FuzzRegression, WideTruncatedImageIsAnErrorNotAnAllocation) {
    const auto path = nm::test::scratchDir() / "wide.bmp";
    writeBytes(path, bmpHeader(8388611, 2, 25));
    EXPECT_THROW(nm::readImage(path), nm::Error);
}
