// The uv atlas: its guarantees checked independently of the packer, charting once and packing at
// several sizes, distortion measures, and `nmkit unwrap`.
#include <cmath>
#include <cstring>
#include <set>
#include <string>

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/union_find.h"
#include "geometry/uv_atlas.h"
#include "io/mesh_io.h"
#include "support/procedural.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

// Everything the atlas guarantees, checked independently of the packer's own rasteriser.
struct AtlasCheck {
    std::size_t outOfRange = 0, flipped = 0, zeroArea = 0;
    std::size_t overlappingTexels = 0;  // texel centres strictly inside two triangles
    std::size_t sharedTexels = 0;       // texels touched by two charts
    std::size_t gutterTexels = 0;       // texels of one chart within `padding` texels of another chart
    std::string firstOverlap;           // which triangles, for the failure message
};

// Separating-axis test of a triangle against the closed texel square [x, x+1] x [y, y+1].
bool touchesTexel(const glm::dvec2 t[3], int x, int y) {
    const glm::dvec2 square[4] = {{x, y}, {x + 1, y}, {x + 1, y + 1}, {x, y + 1}};
    auto separated = [&](const glm::dvec2& axis) {
        double t0 = 1e300, t1 = -1e300, s0 = 1e300, s1 = -1e300;
        for (int k = 0; k < 3; ++k) t0 = std::min(t0, glm::dot(t[k], axis)), t1 = std::max(t1, glm::dot(t[k], axis));
        for (const auto& p : square) s0 = std::min(s0, glm::dot(p, axis)), s1 = std::max(s1, glm::dot(p, axis));
        return t1 < s0 || s1 < t0;
    };
    if (separated({1, 0}) || separated({0, 1})) return false;
    for (int k = 0; k < 3; ++k) {
        const glm::dvec2 e = t[(k + 1) % 3] - t[k];
        if (separated({-e.y, e.x})) return false;
    }
    return true;
}

AtlasCheck checkAtlas(const nm::Mesh& m, const std::vector<std::uint32_t>& chartOf, int size, int padding) {
    AtlasCheck c;
    for (const glm::vec2& uv : m.uvs)
        if (!(uv.x >= 0.0f && uv.x <= 1.0f && uv.y >= 0.0f && uv.y <= 1.0f)) ++c.outOfRange;
    std::vector<int> centreHits(static_cast<std::size_t>(size) * size, -1);
    std::vector<int> chartAt(static_cast<std::size_t>(size) * size, -1);
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
        glm::dvec2 p[3];
        for (int k = 0; k < 3; ++k) p[k] = glm::dvec2(m.uvs[m.indices[3 * t + k]]) * static_cast<double>(size);
        const double area = 0.5 * ((p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y));
        if (area < 0) ++c.flipped;
        if (area == 0) ++c.zeroArea;
        const int x0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].x, p[1].x, p[2].x}))) - 1);
        const int x1 = std::min(size - 1, static_cast<int>(std::floor(std::max({p[0].x, p[1].x, p[2].x}))) + 1);
        const int y0 = std::max(0, static_cast<int>(std::floor(std::min({p[0].y, p[1].y, p[2].y}))) - 1);
        const int y1 = std::min(size - 1, static_cast<int>(std::floor(std::max({p[0].y, p[1].y, p[2].y}))) + 1);
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const std::size_t i = static_cast<std::size_t>(y) * size + x;
                const glm::dvec2 s(x + 0.5, y + 0.5);
                bool inside = area != 0;
                for (int k = 0; k < 3 && inside; ++k) {
                    const glm::dvec2 a = p[k], b = p[(k + 1) % 3];
                    inside = ((b.x - a.x) * (s.y - a.y) - (b.y - a.y) * (s.x - a.x)) * area > 0;
                }
                if (inside && centreHits[i] >= 0) {
                    if (c.overlappingTexels++ == 0)
                        c.firstOverlap = "triangles " + std::to_string(centreHits[i]) + " and " + std::to_string(t) +
                                         " of charts " + std::to_string(chartOf[centreHits[i]]) + " and " +
                                         std::to_string(chartOf[t]) + " at texel " + std::to_string(x) + "," +
                                         std::to_string(y);
                }
                if (inside) centreHits[i] = static_cast<int>(t);
                if (!touchesTexel(p, x, y)) continue;
                const int chart = static_cast<int>(chartOf[t]);
                if (chartAt[i] >= 0 && chartAt[i] != chart && chartAt[i] != -2) {
                    ++c.sharedTexels;
                    chartAt[i] = -2;
                } else if (chartAt[i] == -1) {
                    chartAt[i] = chart;
                }
            }
    }
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const int chart = chartAt[static_cast<std::size_t>(y) * size + x];
            if (chart < 0) continue;
            bool near = false;
            for (int dy = -padding; dy <= padding && !near; ++dy)
                for (int dx = -padding; dx <= padding && !near; ++dx) {
                    const int nx = x + dx, ny = y + dy;
                    if (nx < 0 || ny < 0 || nx >= size || ny >= size) continue;
                    const int other = chartAt[static_cast<std::size_t>(ny) * size + nx];
                    near = other != -1 && other != chart;
                }
            c.gutterTexels += near;
        }
    return c;
}

void expectValidAtlas(const nm::Mesh& input, const nm::UnwrapResult& r, const nm::UnwrapOptions& options,
                      const std::string& name) {
    ASSERT_EQ(r.mesh.triangleCount(), input.triangleCount()) << name;
    ASSERT_EQ(r.mesh.uvs.size(), r.mesh.vertexCount()) << name;
    const AtlasCheck c = checkAtlas(r.mesh, r.chartOfTriangle, options.size, options.padding);
    EXPECT_EQ(c.outOfRange, 0u) << name;
    EXPECT_EQ(c.flipped, 0u) << name;
    EXPECT_EQ(c.zeroArea, 0u) << name;
    EXPECT_EQ(c.overlappingTexels, 0u) << name << ": " << c.firstOverlap;
    EXPECT_EQ(c.sharedTexels, 0u) << name;
    EXPECT_EQ(c.gutterTexels, 0u) << name;
    // Triangles keep their positions: the split only duplicates vertices.
    for (std::size_t i = 0; i < input.indices.size(); ++i)
        ASSERT_EQ(r.mesh.positions[r.mesh.indices[i]], input.positions[input.indices[i]]) << name;
    EXPECT_GT(r.quality.utilisation, 0.3) << name;
    EXPECT_LT(r.quality.l2Stretch, 1.35) << name;
}

void expectValidAtlas(const nm::Mesh& input, const nm::UnwrapOptions& options, const std::string& name) {
    expectValidAtlas(input, nm::unwrap(input, options), options, name);
}

// unwrap and chartMesh + packCharts must agree bit for bit.
void expectSameUnwrap(const nm::UnwrapResult& a, const nm::UnwrapResult& b, const std::string& name) {
    ASSERT_EQ(a.mesh.indices, b.mesh.indices) << name;
    ASSERT_EQ(a.mesh.uvs.size(), b.mesh.uvs.size()) << name;
    EXPECT_EQ(std::memcmp(a.mesh.uvs.data(), b.mesh.uvs.data(), a.mesh.uvs.size() * sizeof(glm::vec2)), 0) << name;
    EXPECT_EQ(a.mesh.positions, b.mesh.positions) << name;
    EXPECT_EQ(a.mesh.normals, b.mesh.normals) << name;
    EXPECT_EQ(a.chartOfTriangle, b.chartOfTriangle) << name;
    EXPECT_EQ(a.quality.charts, b.quality.charts) << name;
    EXPECT_EQ(a.quality.utilisation, b.quality.utilisation) << name;
    EXPECT_EQ(a.quality.l2Stretch, b.quality.l2Stretch) << name;
}

float bumps(float x, float y) { return 0.15f * std::sin(9.0f * x) * std::cos(7.0f * y); }

}  // namespace

TEST(UvAtlas, CubeFacesBecomeSixUndistortedCharts) {
    nm::UnwrapOptions options;
    options.size = 256;
    options.padding = 3;
    const nm::UnwrapResult r = nm::unwrap(nm::test::cube(4), options);
    EXPECT_EQ(r.quality.charts, 6u) << "every 90-degree edge is a crease cut; each face is planar";
    EXPECT_NEAR(r.quality.l2Stretch, 1.0, 1e-6) << "planar charts flatten isometrically";
    EXPECT_NEAR(r.quality.angleDistortion, 1.0, 1e-6);
    // Six equal squares with 3-texel gutters in 256^2: a 3x2 grid of squares of side ~80 would give 0.59.
    EXPECT_GT(r.quality.utilisation, 0.5);
    for (std::size_t t = 0; t < r.mesh.triangleCount(); t += 2)
        EXPECT_EQ(r.chartOfTriangle[t], r.chartOfTriangle[t + 1]) << "the two halves of a grid quad stay together";
}

TEST(UvAtlas, GuaranteesHoldOnCurvedClosedAndOpenMeshes) {
    nm::UnwrapOptions small;
    small.size = 256;
    small.padding = 2;
    expectValidAtlas(nm::test::uvSphere(32, 16, false), small, "sphere");
    expectValidAtlas(nm::test::torus(40, 20, 0.35f), small, "torus");
    expectValidAtlas(nm::test::grid(24, bumps), small, "bumpy grid");
    nm::UnwrapOptions wide;
    wide.size = 512;
    wide.padding = 6;
    expectValidAtlas(nm::test::cube(6), wide, "cube");
    expectValidAtlas(nm::test::uvSphere(24, 12, true), wide, "seam-split sphere");
}

TEST(UvAtlas, MeasureAtlasOnAKnownLayout) {
    // A unit square mapped onto the whole uv square: full coverage, no distortion.
    nm::Mesh m;
    m.positions = {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {0, 2, 0}};
    m.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    m.indices = {0, 1, 2, 0, 2, 3};
    nm::AtlasQuality q = nm::measureAtlas(m, 64);
    EXPECT_EQ(q.utilisation, 1.0);
    EXPECT_EQ(q.charts, 1u);
    EXPECT_NEAR(q.l2Stretch, 1.0, 1e-12);
    EXPECT_NEAR(q.angleDistortion, 1.0, 1e-12);
    EXPECT_NEAR(q.areaDistortion, 0.0, 1e-12);
    // Squash v by 2: singular values 2 and 1 of the uv->surface map, normalised L2 = sqrt((4+1)/2)/sqrt(2).
    for (auto& uv : m.uvs) uv.y *= 0.5f;
    q = nm::measureAtlas(m, 64);
    EXPECT_EQ(q.utilisation, 0.5);
    EXPECT_NEAR(q.l2Stretch, std::sqrt(2.5 / 2.0), 1e-9);
    EXPECT_NEAR(q.angleDistortion, 2.0, 1e-9);
}

TEST(UvAtlas, RejectsBadOptions) {
    nm::UnwrapOptions options;
    options.size = 8;
    EXPECT_THROW(nm::unwrap(nm::test::cube(2), options), nm::Error);
    options.size = 256;
    options.padding = 100;
    EXPECT_THROW(nm::unwrap(nm::test::cube(2), options), nm::Error);
}

TEST(UvAtlas, CommandWritesAnAtlasAtTheSizeAndPaddingItWasGiven) {
    auto dir = nm::test::scratchDir();
    const nm::Mesh sphere = nm::test::uvSphere(24, 12, false);
    nm::writeMesh(dir / "sphere.ply", sphere);
    const auto run = nm::test::runNmkit("unwrap " + nm::test::quote(dir / "sphere.ply") + " -o " +
                                            nm::test::quote(dir / "sphere.obj") + " --size 128 --padding 2",
                                        dir);
    ASSERT_EQ(run.status, 0) << run.output();
    const nm::Mesh out = nm::readMesh(dir / "sphere.obj");
    ASSERT_TRUE(out.hasUvs());
    ASSERT_EQ(out.triangleCount(), 24u * 12u * 2u - 2u * 24u);  // the poles' degenerate triangles dropped
    // Charts from the file alone: triangles sharing a vertex (the same position and uv) are one chart.
    nm::UnionFind charts(out.triangleCount());
    std::vector<std::int64_t> firstTriangleAt(out.vertexCount(), -1);
    for (std::size_t i = 0; i < out.indices.size(); ++i) {
        std::int64_t& first = firstTriangleAt[out.indices[i]];
        if (first < 0) first = static_cast<std::int64_t>(i / 3);
        else charts.join(static_cast<std::uint32_t>(first), static_cast<std::uint32_t>(i / 3));
    }
    std::vector<std::uint32_t> chartOf(out.triangleCount());
    for (std::size_t t = 0; t < chartOf.size(); ++t) chartOf[t] = charts.find(static_cast<std::uint32_t>(t));
    // Every chart inside the 128^2 map, no overlaps, and 2 texels between charts at that size.
    const AtlasCheck c = checkAtlas(out, chartOf, 128, 2);
    EXPECT_EQ(c.outOfRange, 0u);
    EXPECT_EQ(c.flipped, 0u);
    EXPECT_EQ(c.zeroArea, 0u);
    EXPECT_EQ(c.overlappingTexels, 0u) << c.firstOverlap;
    EXPECT_EQ(c.sharedTexels, 0u);
    EXPECT_EQ(c.gutterTexels, 0u);
    EXPECT_GT(std::set<std::uint32_t>(chartOf.begin(), chartOf.end()).size(), 1u) << "a sphere needs a seam";
    // And the very layout nm::unwrap makes with those options, corner for corner.
    nm::UnwrapOptions options;
    options.size = 128;
    options.padding = 2;
    const nm::Mesh expected = nm::unwrap(sphere, options).mesh;
    ASSERT_EQ(expected.triangleCount(), out.triangleCount());
    for (std::size_t i = 0; i < out.indices.size(); ++i) {
        ASSERT_EQ(out.uvs[out.indices[i]], expected.uvs[expected.indices[i]]) << "corner " << i;
        ASSERT_EQ(out.positions[out.indices[i]], expected.positions[expected.indices[i]]) << "corner " << i;
    }
}

TEST(UvAtlas, ChartOnceThenPackEqualsUnwrapAtEverySize) {
    std::vector<std::pair<std::string, nm::Mesh>> meshes{{"torus", nm::test::torus(40, 20, 0.35f)},
                                                         {"bumpy grid", nm::test::grid(24, bumps)},
                                                         {"cube", nm::test::cube(6)}};
    if (std::filesystem::exists(nm::test::sharedData("models/bunny-low-4800.obj")))
        meshes.emplace_back("bunny", nm::readMesh(nm::test::sharedData("models/bunny-low-4800.obj")));
    for (const auto& [name, mesh] : meshes) {
        nm::UnwrapOptions options;
        options.padding = 3;
        const nm::UvCharts charts = nm::chartMesh(mesh, options);
        for (int size : {128, 512, 1024}) {
            if (size == 1024 && name != "bunny") continue;  // the largest size once: it costs the most
            options.size = size;
            const nm::UnwrapResult packed = nm::packCharts(charts, options);
            expectSameUnwrap(nm::unwrap(mesh, options), packed, name + " at " + std::to_string(size));
            EXPECT_EQ(packed.quality.charts, charts.count());
        }
    }
}

TEST(UvAtlas, GuaranteesHoldForOneChartingPackedAtSeveralSizes) {
    NMKIT_REQUIRE_SHARED("models/bunny-low-4800.obj");
    const nm::Mesh bunny = nm::readMesh(nm::test::sharedData("models/bunny-low-4800.obj"));
    nm::UnwrapOptions options;
    options.padding = 4;
    const nm::UvCharts charts = nm::chartMesh(bunny, options);
    double previous = 0.0;
    for (int size : {128, 512, 1024}) {
        options.size = size;
        const nm::UnwrapResult r = nm::packCharts(charts, options);
        expectValidAtlas(bunny, r, options, "bunny at " + std::to_string(size));
        // The same gutter is a smaller share of a larger map.
        EXPECT_GT(r.quality.utilisation, previous) << size;
        previous = r.quality.utilisation;
    }
}

TEST(UvAtlas, PackChartsRejectsBadSizeOrPadding) {
    const nm::UvCharts charts = nm::chartMesh(nm::test::cube(2));
    nm::UnwrapOptions options;
    options.size = 8;
    EXPECT_THROW(nm::packCharts(charts, options), nm::Error);
    options.size = 256;
    options.padding = 33;
    EXPECT_THROW(nm::packCharts(charts, options), nm::Error);
    EXPECT_THROW(nm::packCharts(nm::UvCharts{}, nm::UnwrapOptions{}), nm::Error);
}
