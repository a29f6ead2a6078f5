// Determinism across thread counts, degenerate input, and clean failures of `nmkit bake`.
#include <cmath>
#include <cstring>
#include <xmmintrin.h>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bake/baker.h"
#include "bake/uv_raster.h"
#include "bake_meshes.h"
#include "core/error.h"
#include "io/image.h"
#include "io/nmf.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

nm::Mesh bumpyHigh() {
    nm::test::SineField f;
    return nm::test::gridMesh(
        64, 64, -0.1f, -0.1f, 1.1f, 1.1f, [&](float x, float y) { return f.height(x, y); },
        [&](float x, float y) { return f.normal(x, y); });
}

nm::bake::Maps bakeWithThreads(int threads) {
    nm::bake::BakeOptions s;
    s.width = s.height = 96;
    s.space = nm::bake::Space::Tangent;
    s.samples = 5;
    s.occlusionRays = 69;
    s.bentRays = 37;
    s.displacement = true;
    s.threads = threads;
    // A low-poly with two uv charts and a gutter between them, so dilation runs too.
    nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1, 0.0f, 3);
    for (auto& uv : low.uvs) uv *= 0.45f;
    nm::Mesh second = nm::test::flatPlane(0, 0, 1, 1, 0.0f, 2);
    const auto base = static_cast<std::uint32_t>(low.positions.size());
    for (std::size_t i = 0; i < second.positions.size(); ++i) {
        low.positions.push_back(second.positions[i]);
        low.normals.push_back(second.normals[i]);
        low.uvs.push_back(0.55f + 0.4f * second.uvs[i]);
        low.tangents.push_back(second.tangents[i]);
        low.bitangents.push_back(second.bitangents[i]);
    }
    for (std::uint32_t i : second.indices) low.indices.push_back(base + i);
    return nm::bake::bake(low, bumpyHigh(), s);
}

bool sameBytes(const nm::Image& a, const nm::Image& b) {
    return a.pixels.size() == b.pixels.size() &&
           std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)) == 0;
}

bool anyNaN(const nm::Image& image) {
    for (float v : image.pixels)
        if (!std::isfinite(v)) return true;
    return false;
}

// Two planes over the low plane's square: 0.1 below it with normals tilted to +x, 0.3 above it tilted to +y.
nm::Mesh surfacesBelowAndAbove() {
    nm::Mesh high = nm::test::gridMesh(1, 1, -1, -1, 2, 2, [](float, float) { return -0.1f; },
                                       [](float, float) { return glm::normalize(glm::vec3(1, 0, 1)); });
    nm::test::appendMesh(high, nm::test::gridMesh(1, 1, -1, -1, 2, 2, [](float, float) { return 0.3f; },
                                                  [](float, float) { return glm::normalize(glm::vec3(0, 1, 1)); }));
    return high;
}

nm::test::CliResult runBake(const std::string& arguments, const std::filesystem::path& dir) {
    return nm::test::runNmkit("bake " + arguments, dir);
}

}  // namespace

// The baker flushes denormals on the threads that trace, the caller's included; afterwards the
// caller's floating-point mode must be its own again (tangent frames of tiny triangles need denormals).
TEST(BakeDeterminism, TheCallersFloatingPointModeSurvivesABake) {
    constexpr unsigned kFlushBits = 0x8040;  // MXCSR flush-to-zero and denormals-are-zero
    const unsigned before = _mm_getcsr() & kFlushBits;
    bakeWithThreads(1);
    EXPECT_EQ(_mm_getcsr() & kFlushBits, before);
    const float tiny = 1e-40f;  // a denormal: zero when flushed
    volatile float half = tiny * 0.5f;
    EXPECT_GT(half, 0.0f);
}

TEST(BakeDeterminism, OneAndManyThreadsGiveIdenticalBytes) {
    const nm::bake::Maps one = bakeWithThreads(1);
    const nm::bake::Maps three = bakeWithThreads(3);
    const nm::bake::Maps again = bakeWithThreads(3);
    EXPECT_TRUE(sameBytes(one.normals, three.normals));
    EXPECT_TRUE(sameBytes(one.occlusion, three.occlusion));
    EXPECT_TRUE(sameBytes(one.bentNormals, three.bentNormals));
    EXPECT_TRUE(sameBytes(one.displacement, three.displacement));
    EXPECT_EQ(one.coverage, three.coverage);
    EXPECT_TRUE(sameBytes(three.normals, again.normals));
    EXPECT_TRUE(sameBytes(three.occlusion, again.occlusion));
    // The gutter between the charts was filled.
    std::size_t dilated = 0;
    for (auto c : one.coverage) dilated += c == 2;
    EXPECT_GT(dilated, 0u);
}

TEST(BakeRaster, ConservativeCoverageTouchesEveryTexelOfASliver) {
    // A sliver thinner than a texel that passes between texel centres still owns the texels it touches.
    nm::Mesh m;
    m.positions = {{0, 0, 0}, {1, 0, 0}, {1, 0.01f, 0}};
    m.uvs = {{0.0f, 0.52f}, {1.0f, 0.52f}, {1.0f, 0.53f}};
    m.normals.assign(3, glm::vec3(0, 0, 1));
    m.indices = {0, 1, 2};
    const nm::bake::UvRaster r = nm::bake::rasterizeUvs(m, 16, 16);
    // v in [0.52, 0.53] lies in row 7 (texel rows span v in [1-(y+1)/16, 1-y/16]).
    int covered = 0;
    for (int x = 0; x < 16; ++x) covered += r.at(x, 7).triangle == 0;
    EXPECT_GE(covered, 15);
    for (int x = 0; x < 16; ++x) EXPECT_LT(r.at(x, 7).distance, 0.75f);
}

TEST(BakeRobustness, DegenerateTrianglesNeverGiveNaN) {
    nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1, 0.0f, 2);
    const auto n = static_cast<std::uint32_t>(low.positions.size());
    // Zero uv area with valid positions.
    low.positions.insert(low.positions.end(), {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
    low.uvs.insert(low.uvs.end(), {{0.3f, 0.3f}, {0.3f, 0.3f}, {0.3f, 0.3f}});
    // Zero 3D area and zero normals with a valid uv triangle.
    low.positions.insert(low.positions.end(), {{0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}, {0.5f, 0.5f, 0}});
    low.uvs.insert(low.uvs.end(), {{0.6f, 0.6f}, {0.9f, 0.6f}, {0.6f, 0.9f}});
    for (int k = 0; k < 6; ++k) {
        low.normals.push_back(k < 3 ? glm::vec3(0, 0, 1) : glm::vec3(0.0f));
        low.tangents.emplace_back(0.0f);
        low.bitangents.emplace_back(0.0f);
    }
    low.indices.insert(low.indices.end(), {n, n + 1, n + 2, n + 3, n + 4, n + 5});
    nm::Mesh high = bumpyHigh();
    // A zero-area high-poly triangle too.
    high.indices.insert(high.indices.end(), {0, 0, 0});
    for (auto space : {nm::bake::Space::Object, nm::bake::Space::Tangent}) {
        nm::bake::BakeOptions s;
        s.width = s.height = 64;
        s.space = space;
        s.samples = 10;
        s.occlusionRays = 16;
        s.bentRays = 16;
        s.displacement = true;
        nm::bake::Stats stats;
        const nm::bake::Maps maps = nm::bake::bake(low, high, s, &stats);
        EXPECT_FALSE(anyNaN(maps.normals));
        EXPECT_FALSE(anyNaN(maps.occlusion));
        EXPECT_FALSE(anyNaN(maps.bentNormals));
        EXPECT_FALSE(anyNaN(maps.displacement));
        EXPECT_EQ(stats.degenerateUvTriangles, 1u);
        for (std::size_t i = 0; i < maps.coverage.size(); ++i)
            if (maps.coverage[i]) {
                const float* p = maps.normals.pixels.data() + 3 * i;
                EXPECT_NEAR(p[0] * p[0] + p[1] * p[1] + p[2] * p[2], 1.0f, 1e-4f);
            }
    }
}

TEST(BakeRobustness, MissesFallBackToTheLowPolyNormalAndAreCounted) {
    const nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1);
    const nm::Mesh high = nm::test::flatPlane(5, 5, 6, 6);  // nowhere near
    nm::bake::BakeOptions s;
    s.width = s.height = 8;
    s.space = nm::bake::Space::Object;
    nm::bake::Stats stats;
    const nm::bake::Maps maps = nm::bake::bake(low, high, s, &stats);
    EXPECT_EQ(stats.misses, 64u);
    EXPECT_EQ(stats.hits, 0u);
    EXPECT_EQ(maps.normals.at(3, 3)[2], 1.0f);
}

TEST(BakeRobustness, MaxDistanceAndFrontOnlyChooseHits) {
    const nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1);
    const nm::Mesh high = surfacesBelowAndAbove();
    nm::bake::BakeOptions s;
    s.width = s.height = 4;
    s.space = nm::bake::Space::Object;
    s.displacement = true;
    auto first = [&](const nm::bake::BakeOptions& settings) {
        const nm::bake::Maps m = nm::bake::bake(low, high, settings);
        return std::pair{glm::vec3(m.normals.at(1, 1)[0], m.normals.at(1, 1)[1], m.normals.at(1, 1)[2]),
                         *m.displacement.at(1, 1)};
    };
    auto [closest, d0] = first(s);
    EXPECT_GT(closest.x, 0.7f);
    EXPECT_NEAR(d0, -0.1f, 1e-5f);
    s.frontOnly = true;
    auto [front, d1] = first(s);
    EXPECT_GT(front.y, 0.7f);
    EXPECT_NEAR(d1, 0.3f, 1e-5f);
    s.frontOnly = false;
    s.rule = nm::bake::HitRule::Furthest;
    auto [furthest, d2] = first(s);
    EXPECT_GT(furthest.y, 0.7f);
    EXPECT_NEAR(d2, 0.3f, 1e-5f);
    s.rule = nm::bake::HitRule::Closest;
    s.maxDistance = 0.05f;
    auto [none, d3] = first(s);
    EXPECT_EQ(none.z, 1.0f);
    EXPECT_EQ(d3, 0.0f);
    s.maxDistance = INFINITY;
    s.extrusion = 0.5f;  // from 0.5 above, inwards: the surface at 0.3 first
    auto [caged, d4] = first(s);
    EXPECT_GT(caged.y, 0.7f);
    EXPECT_NEAR(d4, 0.3f, 1e-5f);
}

TEST(BakeRobustness, CageRaysStartOnTheCageAndGoThroughTheSurface) {
    const nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1);
    const nm::Mesh high = surfacesBelowAndAbove();
    nm::bake::BakeOptions s;
    s.width = s.height = 4;
    s.space = nm::bake::Space::Object;
    s.displacement = true;
    // Without a cage the closer surface (below) wins; from a cage at z = 0.5 the one at 0.3 is met first.
    nm::Mesh cage = nm::test::flatPlane(0, 0, 1, 1, 0.5f);
    s.cage = &cage;
    nm::bake::Maps m = nm::bake::bake(low, high, s);
    EXPECT_GT(m.normals.at(1, 1)[1], 0.7f);
    EXPECT_NEAR(*m.displacement.at(1, 1), 0.3f, 1e-5f);
    // A cage at 0.2 lies below the upper surface: its rays go down through the low plane to -0.1.
    cage = nm::test::flatPlane(0, 0, 1, 1, 0.2f);
    m = nm::bake::bake(low, high, s);
    EXPECT_GT(m.normals.at(1, 1)[0], 0.7f);
    EXPECT_NEAR(*m.displacement.at(1, 1), -0.1f, 1e-5f);
    nm::Mesh wrong = nm::test::flatPlane(0, 0, 1, 1, 0.5f, 2);
    s.cage = &wrong;
    EXPECT_THROW(nm::bake::bake(low, high, s), nm::Error);
}

TEST(BakeCli, BadInputsFailCleanlyWithoutOutput) {
    const auto dir = nm::test::scratchDir();
    const auto out = dir / "out.png";
    nm::writeNmf(dir / "low.nmf", nm::test::flatPlane(0, 0, 1, 1));
    nm::writeNmf(dir / "high.nmf", bumpyHigh());
    struct Case {
        std::string args, expect;
    };
    const std::vector<Case> cases = {
        {(dir / "missing.nmf").string() + " " + (dir / "high.nmf").string() + " -o " + out.string(), "missing.nmf"},
        {(dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " -o " + out.string() + " --size 0", "--size"},
        {(dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " -o " + out.string() + " --space sideways",
         "--space"},
        {(dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " -o " + out.string() + " --bogus", "--bogus"},
        {(dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " -o " + out.string() + " --tangents lengyel",
         "expected auto, nmkit or mikktspace"},
        {(dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " -o " + (dir / "out.tga").string() +
             " --16bit --space object",
         "16-bit"},
        {(dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " -o " + (dir / "nodir" / "o.png").string() +
             " --space object",
         "o.png"},
    };
    for (const Case& c : cases) {
        const auto run = runBake(c.args, dir);
        const std::string log = run.output();
        EXPECT_EQ(run.status, 1) << c.args << "\n" << log;
        EXPECT_NE(log.find("error:"), std::string::npos) << log;
        EXPECT_NE(log.find(c.expect), std::string::npos) << log;
        EXPECT_FALSE(std::filesystem::exists(out)) << c.args;
        EXPECT_FALSE(std::filesystem::exists(dir / "out.tga")) << c.args;
    }
    std::size_t leftovers = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) leftovers += e.path().extension() == ".tmp";
    EXPECT_EQ(leftovers, 0u);
}

TEST(BakeCli, WritesEveryMapKind) {
    const auto dir = nm::test::scratchDir();
    nm::writeNmf(dir / "low.nmf", nm::test::flatPlane(0, 0, 1, 1));
    nm::writeNmf(dir / "high.nmf", bumpyHigh());
    const std::string args = (dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " -o " +
                             (dir / "n.png").string() + " --size 32 --space object --occlusion 16 --occlusion-out " +
                             (dir / "ao.png").string() + " --bent 16 --bent-out " + (dir / "bent.png").string() +
                             " --displacement-out " + (dir / "disp.exr").string() + " --samples 5 --json --16bit";
    const auto run = runBake(args, dir);
    ASSERT_EQ(run.status, 0) << run.output();
    EXPECT_EQ(nlohmann::json::parse(run.stdoutText)["misses"].get<int>(), 0) << run.output();
    // --16bit: each PNG's IHDR says 16 bits per sample (the byte after width and height).
    for (const char* f : {"n.png", "ao.png", "bent.png"}) {
        const std::vector<char> bytes = nm::test::readBytes(dir / f);
        ASSERT_GT(bytes.size(), 24u) << f;
        EXPECT_EQ(bytes[24], 16) << f;
    }
    const nm::Image normals = nm::readImage(dir / "n.png"), occlusion = nm::readImage(dir / "ao.png"),
                    bent = nm::readImage(dir / "bent.png"), displacement = nm::readImage(dir / "disp.exr");
    for (const nm::Image* map : {&normals, &occlusion, &bent, &displacement}) {
        ASSERT_EQ(map->width, 32);
        ASSERT_EQ(map->height, 32);
    }
    // The low plane's uv is its position, so each texel's truth is the sine field at its centre.
    const nm::test::SineField field;
    auto vectorAt = [](const nm::Image& map, int x, int y) {
        const float* t = map.at(x, y);
        return glm::vec3(t[0], t[1], t[2]) * 2.0f - 1.0f;
    };
    double worstNormal = 0, worstBentLength = 0, worstDisplacement = 0, occlusionSum = 0;
    float minOcclusion = 1, maxOcclusion = 0;
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) {
            const float u = (x + 0.5f) / 32, v = 1 - (y + 0.5f) / 32;
            worstNormal = std::max(worstNormal, nm::test::angleDegrees(vectorAt(normals, x, y), field.normal(u, v)));
            worstBentLength = std::max(worstBentLength, std::abs(double(glm::length(vectorAt(bent, x, y))) - 1.0));
            worstDisplacement = std::max(worstDisplacement, std::abs(double(*displacement.at(x, y)) - field.height(u, v)));
            const float o = *occlusion.at(x, y);
            minOcclusion = std::min(minOcclusion, o);
            maxOcclusion = std::max(maxOcclusion, o);
            occlusionSum += o;
        }
    std::printf("  normals worst %.3f deg, bent length off by %.2g, displacement off by %.2g, occlusion %.3f..%.3f mean %.3f\n",
                worstNormal, worstBentLength, worstDisplacement, minOcclusion, maxOcclusion, occlusionSum / (32 * 32));
    EXPECT_LT(worstNormal, 2.0);         // the 64^2 grid of the field, linearly interpolated
    EXPECT_LT(worstBentLength, 1e-3);    // unit vectors, 16-bit rounding aside
    EXPECT_LT(worstDisplacement, 2e-3);  // of a field 0.04 high: the grid's chords and 5 samples' average
    EXPECT_GE(minOcclusion, 0.0f);
    EXPECT_LE(maxOcclusion, 1.0f);
    EXPECT_LT(minOcclusion, 0.95f) << "the valleys see the ridges";
}

// On a flat plane both frame conventions are the same frame, so both modes bake the same bytes.
TEST(BakeCli, MikkTSpaceFramesOnAPlaneMatchNmkitFrames) {
    const auto dir = nm::test::scratchDir();
    nm::writeNmf(dir / "low.nmf", nm::test::flatPlane(0, 0, 1, 1));
    nm::writeNmf(dir / "high.nmf", bumpyHigh());
    const std::string common = (dir / "low.nmf").string() + " " + (dir / "high.nmf").string() + " --size 32 -o ";
    for (const std::string& args : {common + (dir / "a.png").string(), common + (dir / "b.png").string() + " --tangents mikktspace"}) {
        const auto run = runBake(args, dir);
        ASSERT_EQ(run.status, 0) << run.output();
    }
    const nm::Image a = nm::readImage(dir / "a.png"), b = nm::readImage(dir / "b.png");
    EXPECT_EQ(a.pixels, b.pixels);
    float spread = 0.0f;  // the bumps must show, or the comparison proves nothing
    for (int x = 0; x < 32; ++x) spread = std::max(spread, std::abs(a.at(x, 16)[0] - a.at(0, 16)[0]));
    EXPECT_GT(spread, 0.05f);
}

// Far from the origin and at a tiny scale: every texel finds its surface, nothing is NaN, and the
// normals are still right to float precision of the positions.
TEST(BakeRobustness, HugeOffsetsAndTinyScales) {
    nm::test::SineField f;
    for (const auto& [scale, offset] : {std::pair{1e-4f, glm::vec3(0.0f)}, std::pair{1.0f, glm::vec3(3e4f, -2e4f, 1e4f)}}) {
        nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1);
        nm::Mesh high = bumpyHigh();
        nm::test::transformMesh(low, glm::mat3(scale), offset);
        nm::test::transformMesh(high, glm::mat3(scale), offset);
        for (auto& n : high.normals) n = glm::normalize(n);
        for (auto& n : low.normals) n = glm::normalize(n);
        nm::bake::BakeOptions s;
        s.width = s.height = 32;
        s.space = nm::bake::Space::Object;
        s.occlusionRays = 16;
        nm::bake::Stats stats;
        const nm::bake::Maps maps = nm::bake::bake(low, high, s, &stats);
        EXPECT_EQ(stats.misses, 0u) << scale;
        EXPECT_FALSE(anyNaN(maps.normals));
        EXPECT_FALSE(anyNaN(maps.occlusion));
        double worst = 0.0;
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) {
                const float* p = maps.normals.at(x, y);
                const glm::vec3 truth = f.normal((x + 0.5f) / 32.0f, 1.0f - (y + 0.5f) / 32.0f);
                worst = std::max(worst, nm::test::angleDegrees(glm::vec3(p[0], p[1], p[2]), truth));
            }
        EXPECT_LT(worst, 2.0) << scale;  // a 64^2 grid of the sine field, linearly interpolated
    }
}
