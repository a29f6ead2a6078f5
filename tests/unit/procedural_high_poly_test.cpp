// The default scene's high-poly source at its shipped size: closed, outward-facing, and on the
// analytic surface (a torus of radii 1 and 0.4 in the XY plane, raised by the tiles and rivets).
#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include <gtest/gtest.h>

#include "geometry/procedural.h"

namespace {

constexpr int kAround = 768, kTube = 256;  // makeEmbossedRingHighPoly's defaults, what the main job bakes

const nm::Mesh& ring() {
    static const nm::Mesh mesh = nm::procedural::makeEmbossedRingHighPoly();
    return mesh;
}

// Vertex (i, j) of the grid sits at u = i / around, v = j / tube.
struct TubePoint {
    glm::dvec3 normal;  // the smooth torus's tube normal there
    double height;      // how far the vertex lies above the smooth torus along it
    double offAxis;     // how far it lies beside that normal line
};

TubePoint onTube(const glm::vec3& position, int i, int j) {
    const double theta = 2.0 * std::numbers::pi * i / kAround, phi = 2.0 * std::numbers::pi * j / kTube;
    const glm::dvec3 core(std::cos(theta), std::sin(theta), 0.0);
    const glm::dvec3 normal(std::cos(phi) * std::cos(theta), std::cos(phi) * std::sin(theta), std::sin(phi));
    const glm::dvec3 offset = glm::dvec3(position) - core;
    const double along = glm::dot(offset, normal);
    return {normal, along - 0.4, glm::length(offset - along * normal)};
}

}  // namespace

TEST(ProceduralHighPoly, EmbossedRingIsClosedAndFacesOutward) {
    const nm::Mesh& mesh = ring();
    ASSERT_EQ(mesh.vertexCount(), std::size_t(kAround) * kTube);
    ASSERT_EQ(mesh.triangleCount(), std::size_t(kAround) * kTube * 2);
    std::vector<std::uint64_t> directedEdges;
    directedEdges.reserve(mesh.indices.size());
    std::size_t inwardTriangles = 0;
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* tri = &mesh.indices[3 * t];
        for (int e = 0; e < 3; ++e) directedEdges.push_back(std::uint64_t(tri[e]) << 32 | tri[(e + 1) % 3]);
        // Winding agrees with the analytic outward normal.
        const glm::vec3 p0 = mesh.positions[tri[0]], p1 = mesh.positions[tri[1]], p2 = mesh.positions[tri[2]];
        const glm::vec3 normalSum = mesh.normals[tri[0]] + mesh.normals[tri[1]] + mesh.normals[tri[2]];
        inwardTriangles += !(glm::dot(glm::cross(p1 - p0, p2 - p0), normalSum) > 0.0f);
    }
    EXPECT_EQ(inwardTriangles, 0u);
    // Closed and consistently oriented: every directed edge once, and its reverse once.
    std::sort(directedEdges.begin(), directedEdges.end());
    EXPECT_EQ(std::adjacent_find(directedEdges.begin(), directedEdges.end()), directedEdges.end()) << "an edge repeats";
    std::size_t unmatched = 0;
    for (std::uint64_t e : directedEdges)
        unmatched += !std::binary_search(directedEdges.begin(), directedEdges.end(), e << 32 | e >> 32);
    EXPECT_EQ(unmatched, 0u);
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) ASSERT_NEAR(glm::length(mesh.normals[v]), 1.0f, 1e-5f);
}

TEST(ProceduralHighPoly, EmbossedRingVerticesLieOnTheAnalyticSurface) {
    const nm::Mesh& mesh = ring();
    ASSERT_EQ(mesh.vertexCount(), std::size_t(kAround) * kTube);
    // Every vertex on its tube normal line, between the groove floor (0) and a rivet's top (0.052);
    // float positions of magnitude ~1.4 are good to ~1e-7.
    double worstOffAxis = 0, lowest = 1, highest = -1;
    for (int j = 0; j < kTube; ++j)
        for (int i = 0; i < kAround; ++i) {
            const TubePoint p = onTube(mesh.positions[std::size_t(j) * kAround + i], i, j);
            worstOffAxis = std::max(worstOffAxis, p.offAxis);
            lowest = std::min(lowest, p.height);
            highest = std::max(highest, p.height);
        }
    EXPECT_LT(worstOffAxis, 1e-6);
    EXPECT_NEAR(lowest, 0.0, 1e-6);
    EXPECT_NEAR(highest, 0.052, 1e-6);
    // Tiles 24 around and 8 along the tube (32 x 32 vertices each), odd rows shifted by half a tile:
    // grooves at the tile edges, a 0.030 plateau past the bevel, a 0.022 dome on it at each centre.
    // Where the height is flat there (all but the bevels) the normal is the smooth tube's.
    struct Probe {
        int i, j;
        double height;
        const char* where;
    };
    for (const Probe& probe : {Probe{0, 0, 0.0, "groove corner"}, Probe{16, 32, 0.0, "groove between rows"},
                               Probe{8, 16, 0.030, "plateau beside the rivet"}, Probe{16, 16, 0.052, "rivet top, row 0"},
                               Probe{0, 48, 0.052, "rivet top, row 1 (shifted half a tile)"},
                               Probe{16, 48, 0.0, "groove between shifted tiles"}}) {
        const std::size_t v = std::size_t(probe.j) * kAround + probe.i;
        const TubePoint p = onTube(mesh.positions[v], probe.i, probe.j);
        EXPECT_NEAR(p.height, probe.height, 1e-6) << probe.where;
        EXPECT_NEAR(glm::dot(glm::dvec3(mesh.normals[v]), p.normal), 1.0, 1e-6) << probe.where;
    }
    // On a bevel (a sixteenth of a tile in from a groove, ~35 deg steep there) the normal leans
    // towards the groove: backwards along the ring where the tile begins, forwards where it ends.
    auto alongTheRing = [&](int i, int j) {
        const double theta = 2.0 * std::numbers::pi * i / kAround;
        return glm::dot(glm::dvec3(mesh.normals[std::size_t(j) * kAround + i]), glm::dvec3(-std::sin(theta), std::cos(theta), 0.0));
    };
    EXPECT_LT(alongTheRing(2, 16), -0.4);
    EXPECT_GT(alongTheRing(30, 16), 0.4);
    // And overall the normals are the surface's: against the mesh's own area-weighted vertex normals
    // they differ by 3.1 deg on average (the smooth tube normal: 20 deg), the most where a rivet's
    // dome meets the plateau at a right angle, which 768 x 256 quads only approximate.
    std::vector<glm::dvec3> faceSum(mesh.vertexCount(), glm::dvec3(0.0));
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* tri = &mesh.indices[3 * t];
        const glm::dvec3 a(mesh.positions[tri[0]]), b(mesh.positions[tri[1]]), c(mesh.positions[tri[2]]);
        for (int k = 0; k < 3; ++k) faceSum[tri[k]] += glm::cross(b - a, c - a);
    }
    std::vector<double> degrees(mesh.vertexCount());
    double mean = 0;
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        const double cosine = glm::dot(glm::normalize(faceSum[v]), glm::dvec3(mesh.normals[v]));
        degrees[v] = glm::degrees(std::acos(std::clamp(cosine, -1.0, 1.0)));
        mean += degrees[v] / static_cast<double>(mesh.vertexCount());
    }
    std::nth_element(degrees.begin(), degrees.begin() + degrees.size() / 2, degrees.end());
    const double median = degrees[degrees.size() / 2];
    EXPECT_LT(mean, 4.0);
    EXPECT_LT(median, 2.0);
}
