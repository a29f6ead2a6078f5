// Numerical stress for the readers and writers: encoded normals through 8- and 16-bit files (angle
// error against the truth), non-unit and zero normals kept exactly by the mesh formats, and
// coordinates offset by 1e6 or scaled by 1e-6 and 1e6 surviving every mesh format bit for bit.
#include <cmath>
#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/tangent_frames.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "support/test_data.h"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = 180.0 / kPi;

// n directions spread evenly over the sphere (Fibonacci lattice), so every octant and every
// quantisation cell shape is sampled.
std::vector<glm::dvec3> sphereDirections(int n) {
    std::vector<glm::dvec3> d;
    const double golden = kPi * (3.0 - std::sqrt(5.0));
    for (int i = 0; i < n; ++i) {
        const double z = 1.0 - (2.0 * i + 1.0) / n;
        const double r = std::sqrt(1.0 - z * z);
        d.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
    }
    return d;
}

struct AngleStats {
    double meanDeg = 0, maxDeg = 0;
};

// Encodes the directions as n * 0.5 + 0.5 into a 64-wide RGB image, writes it as `file` in `format`,
// reads it back, decodes and measures the angle to the truth.
AngleStats roundTrip(const std::vector<glm::dvec3>& dirs, const std::filesystem::path& file, nm::PixelFormat format) {
    const int w = 64, h = static_cast<int>(dirs.size()) / w;
    nm::Image img(w, h, 3);
    for (std::size_t i = 0; i < dirs.size(); ++i)
        for (int c = 0; c < 3; ++c) img.pixels[3 * i + c] = static_cast<float>(dirs[i][c] * 0.5 + 0.5);
    nm::writeImage(file, img, format);
    const nm::Image back = nm::readImage(file);
    EXPECT_EQ(back.width, w);
    EXPECT_EQ(back.height, h);
    EXPECT_EQ(back.channels, 3);
    AngleStats s;
    for (std::size_t i = 0; i < dirs.size(); ++i) {
        glm::dvec3 d;
        for (int c = 0; c < 3; ++c) {
            const float v = back.pixels[3 * i + c];
            EXPECT_TRUE(std::isfinite(v) && v >= 0.0f && v <= 1.0f);
            d[c] = v * 2.0 - 1.0;
        }
        const double angle = std::atan2(glm::length(glm::cross(d, dirs[i])), glm::dot(d, dirs[i])) * kDeg;
        s.meanDeg += angle / static_cast<double>(dirs.size());
        s.maxDeg = std::max(s.maxDeg, angle);
    }
    return s;
}

bool sameBits(const std::vector<glm::vec3>& a, const std::vector<glm::vec3>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(glm::vec3)) == 0;
}

// A small closed box (12 triangles, 24 vertices with face normals and uvs) scaled and offset.
nm::Mesh box(double scale, const glm::dvec3& offset) {
    nm::Mesh m;
    const glm::dvec3 axes[3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
    for (int axis = 0; axis < 3; ++axis)
        for (double side : {-1.0, 1.0}) {
            const glm::dvec3 n = side * axes[axis], u = axes[(axis + 1) % 3], v = axes[(axis + 2) % 3];
            const auto base = static_cast<std::uint32_t>(m.positions.size());
            const double su[4] = {-1, 1, 1, -1}, sv[4] = {-1, -1, 1, 1};
            // Corners go round the other way on the negative side, so every face winds outwards and
            // the triangles use the vertices in order (the order both readers number them in).
            for (int c = 0; c < 4; ++c) {
                const int k = side > 0 ? c : 3 - c;
                m.positions.emplace_back(offset + scale * 0.5 * (n + su[k] * u + sv[k] * v));
                m.normals.emplace_back(n);
                m.uvs.emplace_back(0.5 + 0.5 * su[k], 0.5 + 0.5 * sv[k]);
            }
            const std::uint32_t q[6] = {0, 1, 2, 0, 2, 3};
            for (std::uint32_t i : q) m.indices.push_back(base + i);
        }
    return m;
}

}  // namespace

TEST(StressIo, EightBitNormalsLoseAboutASixthOfADegree) {
    // Rounding each component to 1/255 of [0,1] moves the decoded vector by up to 1/255 per
    // component in [-1,1]: a mean of ~0.16 degrees and at most sqrt(3)/255 rad = 0.39 degrees.
    const auto dirs = sphereDirections(64 * 64);
    const auto dir = nm::test::scratchDir();
    const AngleStats png8 = roundTrip(dirs, dir / "n8.png", nm::PixelFormat::UInt8);
    EXPECT_GT(png8.meanDeg, 0.12);
    EXPECT_LT(png8.meanDeg, 0.22);
    EXPECT_LT(png8.maxDeg, std::asin(std::sqrt(3.0) / 255.0) * kDeg);
    const AngleStats tga8 = roundTrip(dirs, dir / "n8.tga", nm::PixelFormat::UInt8);
    EXPECT_DOUBLE_EQ(tga8.meanDeg, png8.meanDeg) << "TGA and PNG store the same 8-bit values";
    EXPECT_DOUBLE_EQ(tga8.maxDeg, png8.maxDeg);
}

TEST(StressIo, SixteenBitNormalsAre257TimesFiner) {
    const auto dirs = sphereDirections(64 * 64);
    const auto dir = nm::test::scratchDir();
    const AngleStats png8 = roundTrip(dirs, dir / "n8.png", nm::PixelFormat::UInt8);
    const AngleStats png16 = roundTrip(dirs, dir / "n16.png", nm::PixelFormat::UInt16);
    EXPECT_LT(png16.maxDeg, std::asin(std::sqrt(3.0) / 65535.0) * kDeg);
    EXPECT_NEAR(png8.meanDeg / png16.meanDeg, 257.0, 257.0 * 0.1) << "65535 / 255 = 257 steps per 8-bit step";
    const AngleStats exr = roundTrip(dirs, dir / "n.exr", nm::PixelFormat::Float32);
    EXPECT_LT(exr.maxDeg, 1e-4) << "float storage: only the float rounding of n * 0.5 + 0.5";
}

TEST(StressIo, NonUnitAndZeroNormalsInFilesAreKeptAndStillGiveUnitFrames) {
    nm::Mesh m = box(1.0, {0, 0, 0});
    // Lengths 0, 1e-30, 0.5, 3 and 1e30; one normal is exactly zero, one -0.
    const float lengths[] = {0.0f, 1e-30f, 0.5f, 3.0f, 1e30f};
    for (std::size_t v = 0; v < m.vertexCount(); ++v) m.normals[v] *= lengths[v % 5];
    m.normals[1] = glm::vec3(-0.0f, 0.0f, -0.0f);
    const auto dir = nm::test::scratchDir();
    for (const char* ext : {".obj", ".nmf"}) {
        const auto file = dir / (std::string("normals") + ext);
        nm::writeMesh(file, m);
        nm::Mesh back = nm::readMesh(file);
        ASSERT_TRUE(sameBits(back.normals, m.normals)) << ext << ": readers keep normals as they are";
        nm::computeTangentFrames(back);
        for (std::size_t v = 0; v < back.vertexCount(); ++v) {
            const glm::dvec3 t(glm::vec3(back.tangents[v]));
            ASSERT_TRUE(std::isfinite(t.x) && std::isfinite(t.y) && std::isfinite(t.z)) << ext << " vertex " << v;
            EXPECT_NEAR(glm::length(t), 1.0, 1e-6) << ext << " vertex " << v;
            EXPECT_NEAR(glm::length(glm::dvec3(back.bitangents[v])), 1.0, 1e-6) << ext << " vertex " << v;
        }
    }
}

TEST(StressIo, OffsetAndScaledCoordinatesSurviveEveryMeshFormatBitForBit) {
    const struct {
        const char* name;
        double scale;
        glm::dvec3 offset;
    } cases[] = {{"offset 1e6", 1.0, {1e6, -1e6, 1e6 + 0.3}},
                 {"scaled 1e-6", 1e-6, {0, 0, 0}},
                 {"scaled 1e6", 1e6, {0, 0, 0}},
                 {"scaled 1e-30", 1e-30, {0, 0, 0}},
                 {"scaled 1e30 offset", 1e30, {3e30, 0, 0}}};
    const auto dir = nm::test::scratchDir();
    for (const auto& c : cases) {
        const nm::Mesh m = box(c.scale, c.offset);
        for (const char* ext : {".obj", ".nmf"}) {
            const auto file = dir / (std::string("box") + ext);
            nm::writeMesh(file, m);
            const nm::Mesh back = nm::readMesh(file);
            EXPECT_TRUE(sameBits(back.positions, m.positions)) << c.name << " " << ext;
            EXPECT_EQ(back.indices, m.indices) << c.name << " " << ext;
        }
    }
}

TEST(StressIo, DuplicatedVertexLinesStayDistinctAndIdenticalNmfCornersWeld) {
    // OBJ: each distinct (v, vt, vn) index tuple is a vertex, even when two v lines hold the same
    // numbers; NMF has no indices, so corners with identical data are one vertex.
    const auto dir = nm::test::scratchDir();
    const auto obj = dir / "dup.obj";
    std::ofstream(obj) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 4 5\nf 1 2 3\n";
    const nm::Mesh fromObj = nm::readMesh(obj);
    EXPECT_EQ(fromObj.vertexCount(), 5u);
    EXPECT_EQ(fromObj.triangleCount(), 3u);
    const auto nmf = dir / "dup.nmf";
    nm::Mesh withNormals = fromObj;
    withNormals.normals.assign(5, glm::vec3(0, 0, 1));
    nm::writeMesh(nmf, withNormals);
    const nm::Mesh fromNmf = nm::readMesh(nmf);
    EXPECT_EQ(fromNmf.vertexCount(), 3u) << "identical corners weld";
    EXPECT_EQ(fromNmf.indices, (std::vector<std::uint32_t>{0, 1, 2, 0, 1, 2, 0, 1, 2}));
}
