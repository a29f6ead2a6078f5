#include <cmath>
#include <fstream>
#include <functional>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/normals.h"
#include "geometry/tangent_frames.h"
#include "io/mesh_io.h"
#include "io/obj.h"
#include "support/test_data.h"

namespace {

// A (cells x 1) strip of quads in the z = 0 plane, x in [0, cells], y in [0, 1], counter-clockwise seen
// from +z, one vertex per grid point, normals +z, uv from `uvOf(x, y)`.
nm::Mesh strip(int cells, const std::function<glm::vec2(float, float)>& uvOf) {
    nm::Mesh m;
    for (int y = 0; y <= 1; ++y)
        for (int x = 0; x <= cells; ++x) {
            m.positions.emplace_back(x, y, 0);
            m.normals.emplace_back(0, 0, 1);
            m.uvs.push_back(uvOf(static_cast<float>(x), static_cast<float>(y)));
        }
    const auto at = [cells](int x, int y) { return static_cast<std::uint32_t>(y * (cells + 1) + x); };
    for (int x = 0; x < cells; ++x) {
        m.indices.insert(m.indices.end(), {at(x, 0), at(x + 1, 0), at(x + 1, 1)});
        m.indices.insert(m.indices.end(), {at(x, 0), at(x + 1, 1), at(x, 1)});
    }
    return m;
}

void expectVec(const glm::vec3& actual, const glm::vec3& expected, const std::string& what) {
    EXPECT_NEAR(actual.x, expected.x, 1e-6f) << what;
    EXPECT_NEAR(actual.y, expected.y, 1e-6f) << what;
    EXPECT_NEAR(actual.z, expected.z, 1e-6f) << what;
}

// Unit T, T ⟂ N, w = ±1, B = w * cross(N, T), nothing NaN.
void expectOrthonormalFrames(const nm::Mesh& m) {
    ASSERT_TRUE(m.hasTangentFrames());
    ASSERT_EQ(m.tangents.size(), m.vertexCount());
    ASSERT_EQ(m.bitangents.size(), m.vertexCount());
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const glm::vec3 t(m.tangents[v]);
        const float w = m.tangents[v].w;
        const glm::vec3 n = glm::normalize(m.normals[v]);
        ASSERT_TRUE(w == 1.0f || w == -1.0f) << "vertex " << v << " w " << w;
        EXPECT_NEAR(glm::length(t), 1.0f, 1e-5f) << "vertex " << v;
        EXPECT_NEAR(glm::dot(t, n), 0.0f, 1e-5f) << "vertex " << v;
        expectVec(m.bitangents[v], w * glm::cross(n, t), "bitangent of vertex " + std::to_string(v));
    }
}

}  // namespace

TEST(TangentFrames, FlatPlaneWithAlignedUvs) {
    nm::Mesh m = strip(2, [](float x, float y) { return glm::vec2(0.5f * x, y); });
    const nm::Mesh before = m;
    nm::computeTangentFrames(m);
    ASSERT_EQ(m.vertexCount(), before.vertexCount()) << "nothing to split";
    EXPECT_EQ(m.indices, before.indices);
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        EXPECT_EQ(m.tangents[v], glm::vec4(1, 0, 0, 1)) << v;
        EXPECT_EQ(m.bitangents[v], glm::vec3(0, 1, 0)) << v;
        EXPECT_EQ(m.normals[v], glm::vec3(0, 0, 1)) << v;
    }
}

TEST(TangentFrames, FlatPlaneWithRotatedUvs) {
    // u grows along -y, v along +x: T = -y, B = +x, and cross(N, T) = cross(z, -y) = +x, so w = +1.
    nm::Mesh m = strip(2, [](float x, float y) { return glm::vec2(1.0f - y, x); });
    nm::computeTangentFrames(m);
    expectOrthonormalFrames(m);
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        expectVec(glm::vec3(m.tangents[v]), {0, -1, 0}, "tangent");
        EXPECT_EQ(m.tangents[v].w, 1.0f);
        expectVec(m.bitangents[v], {1, 0, 0}, "bitangent");
    }
}

TEST(TangentFrames, ClockwiseWindingKeepsHandednessRelativeToTheNormal) {
    nm::Mesh m = strip(1, [](float x, float y) { return glm::vec2(x, y); });
    for (std::size_t t = 0; t < m.triangleCount(); ++t) std::swap(m.indices[3 * t + 1], m.indices[3 * t + 2]);
    nm::computeTangentFrames(m);
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        EXPECT_EQ(m.tangents[v], glm::vec4(1, 0, 0, 1)) << v;
        EXPECT_EQ(m.bitangents[v], glm::vec3(0, 1, 0)) << v;
    }
}

TEST(TangentFrames, TiltedPlaneFramesFollowTheUvGradient) {
    // The plane z = x, with uv = (x, y): dP/du = (1, 0, 1)/sqrt2, N = (-1, 0, 1)/sqrt2.
    nm::Mesh m = strip(2, [](float x, float y) { return glm::vec2(x, y); });
    const glm::vec3 n = glm::normalize(glm::vec3(-1, 0, 1));
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        m.positions[v].z = m.positions[v].x;
        m.normals[v] = n;
    }
    nm::computeTangentFrames(m);
    expectOrthonormalFrames(m);
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        expectVec(glm::vec3(m.tangents[v]), glm::normalize(glm::vec3(1, 0, 1)), "tangent");
        EXPECT_EQ(m.tangents[v].w, 1.0f);
        expectVec(m.bitangents[v], {0, 1, 0}, "bitangent");
    }
}

TEST(TangentFrames, MirroredUvsSplitSharedVerticesByHandedness) {
    // Left cell u = x, right cell u = 2 - x: mirrored about x = 1, where the vertices share one uv.
    nm::Mesh m = strip(2, [](float x, float y) { return glm::vec2(x <= 1.0f ? x : 2.0f - x, y); });
    const nm::Mesh before = m;
    nm::computeTangentFrames(m);
    expectOrthonormalFrames(m);
    ASSERT_EQ(m.vertexCount(), before.vertexCount() + 2) << "the two vertices on x = 1 are split";
    for (std::size_t i = 0; i < m.indices.size(); ++i) {
        const std::uint32_t v = m.indices[i], old = before.indices[i];
        EXPECT_EQ(m.positions[v], before.positions[old]);
        EXPECT_EQ(m.normals[v], before.normals[old]);
        EXPECT_EQ(m.uvs[v], before.uvs[old]);
        const bool rightCell = i >= 6;
        const std::string where = "corner " + std::to_string(i);
        if (rightCell) {
            EXPECT_EQ(m.tangents[v], glm::vec4(-1, 0, 0, -1)) << where;
        } else {
            EXPECT_EQ(m.tangents[v], glm::vec4(1, 0, 0, 1)) << where;
        }
        expectVec(m.bitangents[v], {0, 1, 0}, "bitangent " + where);
    }
    // Unsplit corners keep their indices; the copies come after the original vertices.
    for (std::size_t i = 0; i < 6; ++i) EXPECT_EQ(m.indices[i], before.indices[i]);
}

TEST(TangentFrames, UvSeamVerticesKeepTheirOwnChartsFrame) {
    // Two quads share the edge x = 1 in position, but the right quad is a separate uv chart rotated
    // by 90 degrees: the OBJ reader gives the seam its own vertices, and each keeps its chart's frame.
    const std::string obj =
        "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 0\nv 2 1 0\n"
        "vt 0 0\nvt 0.4 0\nvt 0 0.4\nvt 0.4 0.4\n"   // left chart: u along +x
        "vt 0.6 1\nvt 1 1\nvt 0.6 0.6\nvt 1 0.6\n"   // right chart: u along +y, v along -x
        "vn 0 0 1\n"
        "f 1/1/1 2/2/1 5/4/1 4/3/1\n"
        "f 2/5/1 3/7/1 6/8/1 5/6/1\n";
    auto path = nm::test::scratchDir() / "seam.obj";
    std::ofstream(path) << obj;
    nm::Mesh m = nm::readObj(path);
    ASSERT_EQ(m.vertexCount(), 8u) << "the 2 seam positions appear once per chart";
    nm::computeTangentFrames(m);
    expectOrthonormalFrames(m);
    EXPECT_EQ(m.vertexCount(), 8u) << "no mirroring, so no further split";
    for (std::size_t i = 0; i < m.indices.size(); ++i) {
        const std::uint32_t v = m.indices[i];
        const bool rightChart = i >= 6;
        expectVec(glm::vec3(m.tangents[v]), rightChart ? glm::vec3(0, 1, 0) : glm::vec3(1, 0, 0),
                  "tangent of corner " + std::to_string(i));
        EXPECT_EQ(m.tangents[v].w, 1.0f);
    }
}

TEST(TangentFrames, DegenerateTrianglesAddNothingAndUnframedVerticesGetTheFallback) {
    nm::Mesh m;
    // 0-2: a good triangle with uv along a rotated direction; 3-5: zero area (collinear);
    // 6-8: zero uv area; vertex 9 is on a zero-area triangle with the good triangle's vertices.
    m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 0, 1}, {2, 0, 1},
                   {0, 0, 2}, {1, 0, 2}, {0, 1, 2}, {0.5f, 0, 0}};
    m.normals = {{0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1}, {0, 0, 1},
                 {0, 0, 1}, {1, 0, 0}, {1, 0, 0}, {1, 0, 0}, {0, 0, 1}};
    m.uvs = {{0, 0}, {0, 1}, {-1, 0}, {0, 0}, {1, 0}, {0, 1}, {0.3f, 0.3f}, {0.3f, 0.3f}, {0.3f, 0.3f}, {0, 0.5f}};
    m.indices = {0, 1, 2, 3, 4, 5, 6, 7, 8, 0, 9, 1};
    nm::computeTangentFrames(m);
    expectOrthonormalFrames(m);
    ASSERT_EQ(m.vertexCount(), 10u);
    for (std::size_t v = 0; v < 3; ++v) {
        expectVec(glm::vec3(m.tangents[v]), {0, -1, 0}, "good triangle tangent");
        expectVec(m.bitangents[v], {1, 0, 0}, "good triangle bitangent");
    }
    // Fallback: the axis least aligned with N, orthogonalised; w = +1.
    for (std::size_t v = 3; v < 6; ++v) {
        EXPECT_EQ(m.tangents[v], glm::vec4(1, 0, 0, 1)) << v;
        EXPECT_EQ(m.bitangents[v], glm::vec3(0, 1, 0)) << v;
    }
    for (std::size_t v = 6; v < 9; ++v) {
        EXPECT_EQ(m.tangents[v], glm::vec4(0, 1, 0, 1)) << v;
        EXPECT_EQ(m.bitangents[v], glm::vec3(0, 0, 1)) << v;
    }
    EXPECT_EQ(m.tangents[9], glm::vec4(1, 0, 0, 1));
}

TEST(TangentFrames, RequiresNormalsAndUvs) {
    nm::Mesh m = strip(1, [](float x, float y) { return glm::vec2(x, y); });
    nm::Mesh noNormals = m;
    noNormals.normals.clear();
    EXPECT_THROW(nm::computeTangentFrames(noNormals), nm::Error);
    nm::Mesh noUvs = m;
    noUvs.uvs.clear();
    EXPECT_THROW(nm::computeTangentFrames(noUvs), nm::Error);
}

TEST(TangentFrames, MirroredChartsOfTheLowBunny) {
    NMKIT_REQUIRE_SHARED("models/bunny-low-4800.obj");
    nm::Mesh m = nm::readMesh(nm::test::sharedData("models/bunny-low-4800.obj"));
    const nm::Mesh before = m;
    nm::computeTangentFrames(m);
    expectOrthonormalFrames(m);
    std::size_t negative = 0, agreeing = 0, counted = 0;
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
        const std::uint32_t* tri = &m.indices[3 * t];
        const glm::dvec3 e1 = glm::dvec3(m.positions[tri[1]] - m.positions[tri[0]]);
        const glm::dvec3 e2 = glm::dvec3(m.positions[tri[2]] - m.positions[tri[0]]);
        const glm::dvec2 d1 = glm::dvec2(m.uvs[tri[1]] - m.uvs[tri[0]]);
        const glm::dvec2 d2 = glm::dvec2(m.uvs[tri[2]] - m.uvs[tri[0]]);
        const double uvArea = d1.x * d2.y - d2.x * d1.y;
        if (std::fabs(uvArea) < 1e-12) continue;
        const glm::dvec3 dPdu = (e1 * d2.y - e2 * d1.y) / uvArea;
        for (int c = 0; c < 3; ++c) {
            const std::uint32_t v = tri[c];
            EXPECT_EQ(m.positions[v], before.positions[before.indices[3 * t + c]]);
            EXPECT_EQ(m.uvs[v], before.uvs[before.indices[3 * t + c]]);
            // Every corner's vertex has the handedness of its triangle, seen from the vertex normal.
            const double facing = glm::dot(glm::dvec3(m.normals[v]), glm::cross(e1, e2));
            const float expected = (uvArea > 0) == (facing > 0) ? 1.0f : -1.0f;
            EXPECT_EQ(m.tangents[v].w, expected) << "triangle " << t;
            negative += expected < 0;
            agreeing += glm::dot(glm::dvec3(glm::vec3(m.tangents[v])), dPdu) > 0.0;
            ++counted;
        }
    }
    EXPECT_GT(negative, counted / 4) << "about half of the charts are mirrored";
    EXPECT_GT(agreeing, counted * 98 / 100) << "tangents point along +u";
}

TEST(SmoothNormals, AreaWeightedAndSharedAcrossSeams) {
    // A roof: the big triangle faces +z, the small one faces +x; vertex 0/1 lie on the ridge.
    nm::Mesh m;
    m.positions = {{0, 0, 0}, {0, 1, 0}, {-3, 0, 0}, {0, 0, 0}, {0, 1, 0}, {0, 0, -1}};
    m.indices = {0, 1, 2, 4, 3, 5};  // vertices 3 and 4 repeat 0 and 1 (a uv seam, say)
    nm::computeSmoothNormals(m);
    ASSERT_EQ(m.normals.size(), 6u);
    // Areas 1.5 and 0.5: the sum of the cross products is (0.5, 0, 1.5)*2.
    const glm::vec3 ridge = glm::normalize(glm::vec3(1, 0, 3));
    for (std::uint32_t v : {0u, 1u, 3u, 4u}) expectVec(m.normals[v], ridge, "ridge vertex " + std::to_string(v));
    expectVec(m.normals[2], {0, 0, 1}, "big triangle only");
    expectVec(m.normals[5], {1, 0, 0}, "small triangle only");
}

TEST(SmoothNormals, DegenerateTrianglesGiveTheFallback) {
    nm::Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    m.indices = {0, 1, 2};
    nm::computeSmoothNormals(m);
    for (const glm::vec3& n : m.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
}

// Numbers in order of first appearance, -0 equal to +0, every repeat found: a 200 x 200 grid listed twice
// (the second time shuffled) fills the table to 40 % with many probe chains.
TEST(SmoothNormals, GroupByPositionNumbersEachPositionOnceInOrder) {
    std::vector<glm::vec3> positions;
    for (int y = 0; y < 200; ++y)
        for (int x = 0; x < 200; ++x) positions.emplace_back(x * 0.01f, y * 0.01f, 0.0f);
    const std::size_t distinct = positions.size();
    for (std::size_t k = 0; k < distinct; ++k) positions.push_back(positions[(k * 7919) % distinct]);
    positions.push_back({-0.0f, 0.0f, -0.0f});  // the first grid point, with negative zeros
    std::vector<std::uint32_t> groupOf;
    ASSERT_EQ(nm::groupByPosition(positions, groupOf), distinct);
    ASSERT_EQ(groupOf.size(), positions.size());
    for (std::size_t v = 0; v < distinct; ++v) EXPECT_EQ(groupOf[v], v);
    for (std::size_t k = 0; k < distinct; ++k) EXPECT_EQ(groupOf[distinct + k], (k * 7919) % distinct);
    EXPECT_EQ(groupOf.back(), 0u);
}
