#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/mikktspace_tangents.h"
#include "support/procedural.h"

namespace {

// A 2x1 strip in z = 0 with normals +z. Left square: u = x; right square mirrored: u = 2 - x.
// The middle column (x = 1) has the same uv on both sides, so it is shared by both halves.
nm::Mesh mirroredStrip() {
    nm::Mesh m;
    for (int y = 0; y <= 1; ++y)
        for (int x = 0; x <= 2; ++x) {
            m.positions.emplace_back(x, y, 0);
            m.normals.emplace_back(0, 0, 1);
            m.uvs.emplace_back(x <= 1 ? x : 2 - x, y);
        }
    m.indices = {0, 1, 4, 0, 4, 3, 1, 2, 5, 1, 5, 4};
    return m;
}

void expectNear(const glm::vec3& a, const glm::vec3& b, float eps = 1e-6f) {
    EXPECT_NEAR(glm::length(a - b), 0.0f, eps) << a.x << "," << a.y << "," << a.z << " vs " << b.x << "," << b.y
                                               << "," << b.z;
}

}  // namespace

TEST(MikkTSpace, PlaneTangentsFollowU) {
    nm::Mesh m = nm::test::grid(3);
    m.normals.assign(m.vertexCount(), {0, 0, 1});
    for (auto& p : m.positions) m.uvs.emplace_back(p.x, p.y);
    nm::computeMikkTSpaceTangents(m);
    EXPECT_EQ(m.vertexCount(), 16u) << "no split on a plain uv plane";
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        expectNear(glm::vec3(m.tangents[v]), {1, 0, 0});
        EXPECT_EQ(m.tangents[v].w, 1.0f);
        expectNear(m.bitangents[v], {0, 1, 0});
    }
}

TEST(MikkTSpace, MirroredUvsSplitTheSharedColumn) {
    nm::Mesh m = mirroredStrip();
    nm::computeMikkTSpaceTangents(m);
    ASSERT_EQ(m.vertexCount(), 8u) << "the two middle vertices get a mirrored copy each";
    for (std::size_t t = 0; t < m.triangleCount(); ++t)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = m.indices[3 * t + k];
            const bool right = t >= 2;
            // +u runs along +x on the left and -x on the right; +v is +y on both, so w flips.
            expectNear(glm::vec3(m.tangents[v]), {right ? -1.0f : 1.0f, 0, 0});
            EXPECT_EQ(m.tangents[v].w, right ? -1.0f : 1.0f);
            expectNear(m.bitangents[v], {0, 1, 0});
        }
    // The copies keep position, normal and uv.
    EXPECT_EQ(m.positions[6], m.positions[1]);
    EXPECT_EQ(m.uvs[7], m.uvs[4]);
}

TEST(MikkTSpace, UvSeamKeepsSeparateVerticesAndSmoothTangents) {
    // A seam-split sphere: the seam duplicates differ in uv, so each side keeps its own vertex.
    nm::Mesh m = nm::test::uvSphere(16, 8, true);
    m.normals = m.positions;
    for (std::size_t r = 0, i = 0; r <= 8; ++r)
        for (int s = 0; s <= 16; ++s, ++i) m.uvs.emplace_back(s / 16.0f, 1.0f - r / 8.0f);
    const std::size_t before = m.vertexCount();
    nm::computeMikkTSpaceTangents(m);
    EXPECT_EQ(m.vertexCount(), before) << "seam vertices already differ in uv: nothing to split";
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const glm::vec3 p = m.positions[v];
        if (std::abs(p.z) > 0.75f) continue;  // near the poles the facets' u gradients turn strongly
        // u runs with longitude: the tangent is close to the eastward direction (-y, x, 0); the facets'
        // alternating diagonals tilt it by a few degrees, equally on both sides of the seam.
        EXPECT_GT(glm::dot(glm::vec3(m.tangents[v]), glm::normalize(glm::vec3(-p.y, p.x, 0.0f))), 0.99f) << v;
        EXPECT_EQ(m.tangents[v].w, 1.0f);
    }
}

TEST(MikkTSpace, ResultDoesNotDependOnTriangleOrder) {
    nm::Mesh m = nm::test::torus(12, 8, 0.4f);
    m.normals.resize(m.vertexCount());
    for (std::size_t v = 0; v < m.vertexCount(); ++v) {
        const glm::vec3 p = m.positions[v];
        const glm::vec3 ring = glm::normalize(glm::vec3(p.x, p.y, 0.0f));
        m.normals[v] = glm::normalize(p - ring);
        m.uvs.emplace_back(std::atan2(p.y, p.x), std::asin(std::clamp(p.z / 0.4f, -1.0f, 1.0f)));
    }
    nm::Mesh shuffled = m;
    std::vector<std::size_t> order(m.triangleCount());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::shuffle(order.begin(), order.end(), std::mt19937(7));
    for (std::size_t i = 0; i < order.size(); ++i)
        for (int k = 0; k < 3; ++k) shuffled.indices[3 * i + k] = m.indices[3 * order[i] + (k + i) % 3];
    nm::computeMikkTSpaceTangents(m);
    nm::computeMikkTSpaceTangents(shuffled);
    for (std::size_t i = 0; i < order.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            const glm::vec4 a = m.tangents[m.indices[3 * order[i] + (k + i) % 3]];
            const glm::vec4 b = shuffled.tangents[shuffled.indices[3 * i + k]];
            expectNear(glm::vec3(a), glm::vec3(b), 1e-6f);
            EXPECT_EQ(a.w, b.w);
        }
}

TEST(MikkTSpace, NeedsNormalsAndUvs) {
    nm::Mesh m = nm::test::grid(2);
    EXPECT_THROW(nm::computeMikkTSpaceTangents(m), nm::Error);
}
