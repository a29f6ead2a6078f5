// NMF files built byte by byte: broken chunk structure is reported with file and byte offset, and
// unknown chunks are skipped.
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/nmf.h"
#include "support/test_data.h"

namespace {

class Bytes {
public:
    Bytes& id(const char* fourChars) { return raw(fourChars, 4); }
    Bytes& i32(std::int32_t v) { return raw(&v, 4); }
    Bytes& f32(float v) { return raw(&v, 4); }
    Bytes& raw(const void* p, std::size_t n) {
        data.insert(data.end(), static_cast<const char*>(p), static_cast<const char*>(p) + n);
        return *this;
    }
    // One triangle: positions (0,0,0) (1,0,0) (0,1,0), normals +z, uvs = positions.xy.
    Bytes& triangle() {
        const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
        for (float v : p) f32(v);
        for (int c = 0; c < 3; ++c) f32(0).f32(0).f32(1);
        const float uv[6] = {0, 0, 1, 0, 0, 1};
        for (float v : uv) f32(v);
        return *this;
    }
    std::vector<char> data;
};

constexpr std::int32_t kOneTriangleTris = 4 + 96;  // count + one triangle

std::filesystem::path write(const Bytes& b) {
    auto path = nm::test::scratchDir() / "built.nmf";
    std::ofstream(path, std::ios::binary).write(b.data.data(), static_cast<std::streamsize>(b.data.size()));
    return path;
}

// readNmf's message for these bytes; it must name the file and the byte offset `offset`.
std::string errorAt(const Bytes& b, std::uint64_t offset) {
    auto path = write(b);
    try {
        nm::readNmf(path);
    } catch (const nm::Error& e) {
        const std::string message = e.what();
        EXPECT_NE(message.find(path.string() + ": byte offset " + std::to_string(offset) + ":"), std::string::npos)
            << message;
        return message;
    }
    ADD_FAILURE() << "no error";
    return "";
}

bool contains(const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; }

}  // namespace

TEST(NmfBadInput, WellFormedOneTriangleReads) {
    Bytes b;
    b.id("NMF ").i32(8 + kOneTriangleTris).id("TRIS").i32(kOneTriangleTris).i32(1).triangle();
    nm::Mesh m = nm::readNmf(write(b));
    ASSERT_EQ(m.triangleCount(), 1u);
    EXPECT_EQ(m.positions[1], glm::vec3(1, 0, 0));
    EXPECT_EQ(m.normals[2], glm::vec3(0, 0, 1));
    EXPECT_EQ(m.uvs[2], glm::vec2(0, 1));
}

TEST(NmfBadInput, ChunkSizeRunningPastTheEnd) {
    Bytes b;
    b.id("NMF ").i32(8 + kOneTriangleTris + 50).id("TRIS").i32(kOneTriangleTris).i32(1).triangle();
    std::string m = errorAt(b, 4);
    EXPECT_TRUE(contains(m, "chunk 'NMF ' claims 158 bytes, but only 108 remain")) << m;

    Bytes inner;
    inner.id("NMF ").i32(8 + kOneTriangleTris).id("TRIS").i32(kOneTriangleTris + 4).i32(1).triangle();
    m = errorAt(inner, 12);
    EXPECT_TRUE(contains(m, "chunk 'TRIS' claims 104 bytes, but only 100 remain in its parent")) << m;
}

TEST(NmfBadInput, NegativeChunkSize) {
    Bytes b;
    b.id("NMF ").i32(-8).id("TRIS").i32(kOneTriangleTris).i32(1).triangle();
    std::string m = errorAt(b, 4);
    EXPECT_TRUE(contains(m, "chunk 'NMF ' has negative size -8")) << m;
}

TEST(NmfBadInput, MissingTrisChunk) {
    Bytes b;
    b.id("NMF ").i32(8 + 4).id("INFO").i32(4).i32(7);
    std::string m = errorAt(b, 8);
    EXPECT_TRUE(contains(m, "no 'TRIS' chunk found in chunk 'NMF '")) << m;
}

TEST(NmfBadInput, MissingNmfChunk) {
    Bytes b;
    b.id("TRIS").i32(kOneTriangleTris).i32(1).triangle();
    std::string m = errorAt(b, 0);
    EXPECT_TRUE(contains(m, "no 'NMF ' chunk found in the file")) << m;
}

TEST(NmfBadInput, UnknownChunksAreSkippedAtBothLevels) {
    Bytes b;
    b.id("JUNK").i32(3).raw("abc", 3);  // before the top-level chunk, odd size
    b.id("NMF ").i32(8 + 5 + 8 + kOneTriangleTris);
    b.id("XTRA").i32(5).raw("12345", 5);
    b.id("TRIS").i32(kOneTriangleTris).i32(1).triangle();
    nm::Mesh m = nm::readNmf(write(b));
    ASSERT_EQ(m.triangleCount(), 1u);
    EXPECT_EQ(m.positions[2], glm::vec3(0, 1, 0));
}

TEST(NmfBadInput, TruncatedChunkHeader) {
    Bytes b;
    b.id("NMF ").raw("\x01\x00", 2);
    std::string m = errorAt(b, 0);
    EXPECT_TRUE(contains(m, "expected an 8-byte chunk header, but only 6 bytes remain")) << m;
}

TEST(NmfBadInput, ZeroTriangles) {
    Bytes b;
    b.id("NMF ").i32(8 + 4).id("TRIS").i32(4).i32(0);
    std::string m = errorAt(b, 16);
    EXPECT_TRUE(contains(m, "triangle count 0")) << m;
}
