// The default scene's high-poly source: closed, outward-facing, and on the analytic surface.
#include <map>

#include <gtest/gtest.h>

#include "geometry/procedural.h"

TEST(ProceduralHighPoly, EmbossedRingIsClosedAndFacesOutward) {
    const nm::Mesh mesh = nm::procedural::makeEmbossedRingHighPoly(48, 16);
    ASSERT_EQ(mesh.triangleCount(), 48u * 16u * 2u);
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> directedEdges;
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* tri = &mesh.indices[3 * t];
        for (int e = 0; e < 3; ++e) ++directedEdges[{tri[e], tri[(e + 1) % 3]}];
        // Winding agrees with the analytic outward normal.
        const glm::vec3 p0 = mesh.positions[tri[0]], p1 = mesh.positions[tri[1]], p2 = mesh.positions[tri[2]];
        const glm::vec3 normalSum = mesh.normals[tri[0]] + mesh.normals[tri[1]] + mesh.normals[tri[2]];
        EXPECT_GT(glm::dot(glm::cross(p1 - p0, p2 - p0), normalSum), 0.0f)
            << "triangle " << t;
    }
    // Closed and consistently oriented: every directed edge once, and its reverse once.
    for (const auto& [edge, count] : directedEdges) {
        ASSERT_EQ(count, 1);
        ASSERT_EQ(directedEdges.count({edge.second, edge.first}), 1u);
    }
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) ASSERT_NEAR(glm::length(mesh.normals[v]), 1.0f, 1e-5f);
}
