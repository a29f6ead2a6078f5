#include <map>
#include <set>

#include <gtest/gtest.h>

#include "core/error.h"
#include "geometry/simplify.h"
#include "io/mesh_io.h"
#include "support/run_tool.h"
#include "support/test_data.h"
#include "support/procedural.h"

namespace {

// Edges used by exactly one triangle.
std::size_t borderEdgeCount(const nm::Mesh& m) {
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> uses;
    for (std::size_t t = 0; t < m.triangleCount(); ++t)
        for (int k = 0; k < 3; ++k) {
            std::uint32_t a = m.indices[3 * t + k], b = m.indices[3 * t + (k + 1) % 3];
            ++uses[{std::min(a, b), std::max(a, b)}];
        }
    std::size_t n = 0;
    for (auto& [edge, count] : uses) n += count == 1;
    return n;
}

float bump(float x, float y) { return 0.05f * std::sin(6.0f * x) * std::cos(5.0f * y); }

}  // namespace

TEST(Simplify, SphereReachesTheTargetAndStaysOnTheSurface) {
    // The seam-split sphere also checks welding: without it the seam would stay an open border.
    nm::Mesh sphere = nm::test::uvSphere(96, 48, true);
    ASSERT_GT(borderEdgeCount(sphere), 0u);
    nm::SimplifyOptions options;
    options.targetTriangles = 800;
    nm::SimplifyResult r = nm::simplify(sphere, options);
    EXPECT_EQ(r.inputTriangles, sphere.triangleCount());
    EXPECT_LE(r.mesh.triangleCount(), 800u);
    EXPECT_GE(r.mesh.triangleCount(), 760u);
    EXPECT_EQ(borderEdgeCount(r.mesh), 0u) << "the welded sphere must come out closed";
    ASSERT_EQ(r.mesh.normals.size(), r.mesh.vertexCount());
    EXPECT_TRUE(r.mesh.uvs.empty());
    for (std::size_t i = 0; i < r.mesh.vertexCount(); ++i) {
        // Collapses keep vertices on the input, so every vertex lies on the unit sphere.
        EXPECT_NEAR(glm::length(r.mesh.positions[i]), 1.0f, 1e-5f);
        EXPECT_NEAR(glm::length(r.mesh.normals[i]), 1.0f, 1e-5f);
        EXPECT_GT(glm::dot(r.mesh.normals[i], r.mesh.positions[i]), 0.97f) << "smooth normal points outward";
    }
    // 800 triangles over a unit sphere: chord sag of about 1/100 of the radius; meshoptimizer's
    // estimate must be of that order, neither zero nor large.
    EXPECT_GT(r.absoluteError, 1e-4f);
    EXPECT_LT(r.absoluteError, 0.05f);
    EXPECT_NEAR(r.absoluteError, r.relativeError * 2.0f, 1e-6f) << "the sphere's extent is 2";
}

TEST(Simplify, RatioAndLockedBordersKeepTheOutline) {
    nm::Mesh g = nm::test::grid(40, bump);
    nm::SimplifyOptions options;
    options.targetRatio = 0.1f;
    nm::SimplifyResult r = nm::simplify(g, options);
    EXPECT_LE(r.mesh.triangleCount(), 320u);
    // Every input border vertex survives with its exact position.
    std::set<std::tuple<float, float, float>> kept;
    for (auto& p : r.mesh.positions) kept.insert({p.x, p.y, p.z});
    for (auto& p : g.positions) {
        if (p.x == 0.0f || p.y == 0.0f || p.x == 1.0f || p.y == 1.0f) {
            EXPECT_TRUE(kept.count({p.x, p.y, p.z})) << p.x << "," << p.y;
        }
    }
    EXPECT_EQ(borderEdgeCount(r.mesh), 160u);

    options.lockBorders = false;
    nm::SimplifyResult free = nm::simplify(g, options);
    EXPECT_LT(borderEdgeCount(free.mesh), 160u) << "a free border simplifies too";
}

TEST(Simplify, RejectsEmptyTargets) {
    nm::SimplifyOptions options;
    options.targetRatio = 0.0f;
    EXPECT_THROW(nm::simplify(nm::test::grid(4), options), nm::Error);
    options.targetRatio = 0.001f;  // rounds to zero triangles of 32
    EXPECT_THROW(nm::simplify(nm::test::grid(4), options), nm::Error);
}

TEST(Simplify, CommandWritesTheReducedMesh) {
    auto dir = nm::test::scratchDir();
    nm::writeMesh(dir / "high.ply", nm::test::uvSphere(64, 32, false));
    const auto run = nm::test::runNmkit(
        "simplify " + nm::test::quote(dir / "high.ply") + " -o " + nm::test::quote(dir / "low.ply") + " --triangles 300", dir);
    ASSERT_EQ(run.status, 0) << run.output();
    nm::Mesh low = nm::readMesh(dir / "low.ply");
    EXPECT_LE(low.triangleCount(), 300u);
    EXPECT_GE(low.triangleCount(), 280u);
    EXPECT_TRUE(low.hasNormals());
    const auto both = nm::test::runNmkit("simplify " + nm::test::quote(dir / "high.ply") + " -o " +
                                             nm::test::quote(dir / "x.ply") + " --triangles 300 --ratio 0.5",
                                         dir);
    EXPECT_NE(both.status, 0) << "--triangles and --ratio together are refused";
    EXPECT_NE(both.stderrText.find("error:"), std::string::npos) << both.output();
}
