// Ray packets at every width, on whatever ISA Embree runs (NMKIT_EMBREE_CONFIG picks one: tests/isa_matrix.sh),
// and the bakes that leave packet lanes empty: tiny maps, a real mesh with occlusion.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "bake/baker.h"
#include "bake/ray_scene.h"
#include "bake/sampling.h"
#include "bake_meshes.h"
#include "io/image.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// Every float of the packet +inf: an untouched lane then looks like a ray Embree's wide-packet fallback
// takes as active (tnear <= tfar) with an origin its kernels refuse (their assertion aborts the process).
void poison(nm::bake::RayPacketMemory& memory) {
    const float inf = kInf;
    for (std::size_t i = 0; i + sizeof inf <= memory.bytes.size(); i += sizeof inf)
        std::memcpy(&memory.bytes[i], &inf, sizeof inf);
}

// Rays from near the centre of a closed sphere in spread directions; every third one and one NaN are
// no rays at all.
std::vector<nm::bake::RayQuery> spreadQueries(std::size_t count) {
    std::vector<nm::bake::RayQuery> queries(count);
    for (std::size_t i = 0; i < count; ++i) {
        const float z = 1.0f - 2.0f * nm::bake::unitFloat(nm::bake::hash32(static_cast<std::uint32_t>(2 * i)));
        const float phi = 6.2831853f * nm::bake::unitFloat(nm::bake::hash32(static_cast<std::uint32_t>(2 * i + 1)));
        const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
        const glm::vec3 d(r * std::cos(phi), r * std::sin(phi), z);
        queries[i] = {glm::vec3(0.01f * static_cast<float>(i % 5), -0.02f, 0.015f), d, i % 3 == 2 ? -1.0f : 5.0f};
    }
    if (count > 4) queries[4].tfar = std::numeric_limits<float>::quiet_NaN();
    return queries;
}

}  // namespace

TEST(RayPackets, EveryWidthMatchesSingleRaysWhateverTheEmptyLanesHeld) {
    const nm::Mesh sphere = nm::test::closedSphere(6, 1.0f, false);
    const nm::bake::RayScene scene(sphere);
    const nm::bake::FlushToZeroScope flushToZero;
    // Counts that leave the last packet of each width partly empty.
    for (const std::size_t count : {1u, 3u, 7u, 13u, 37u}) {
        const std::vector<nm::bake::RayQuery> queries = spreadQueries(count);
        for (const int width : {1, 4, 8, 16}) {
            nm::bake::RayPacketMemory memory;
            poison(memory);
            std::vector<nm::bake::RayAnswer> answers(count);
            scene.intersect(queries.data(), count, answers.data(), memory, width);
            for (std::size_t i = 0; i < count; ++i) {
                SCOPED_TRACE("width " + std::to_string(width) + ", ray " + std::to_string(i) + " of " + std::to_string(count));
                const nm::bake::RayQuery& q = queries[i];
                if (!(q.tfar >= 0.0f)) {
                    EXPECT_EQ(answers[i].t, kInf);
                    continue;
                }
                nm::bake::RayScene::Hit hit;
                ASSERT_TRUE(scene.intersect(q.origin, q.direction, 0.0f, q.tfar, &hit));  // closed: every ray hits
                EXPECT_EQ(answers[i].t, hit.t);
                EXPECT_EQ(answers[i].triangle, hit.triangle);
                // On the unit sphere, within the sag of its largest facets.
                EXPECT_NEAR(glm::length(q.origin + answers[i].t * q.direction), 1.0f, 0.03f);
            }
        }
    }
}

// Origins and directions Embree's kernels refuse (and assert on) are misses, in every width, not aborts.
TEST(RayPackets, RaysEmbreeCannotTraceMissInsteadOfAborting) {
    const nm::bake::RayScene scene(nm::test::closedSphere(4, 1.0f, false));
    const nm::bake::FlushToZeroScope flushToZero;
    const float nan = std::numeric_limits<float>::quiet_NaN();
    const std::vector<nm::bake::RayQuery> queries = {{glm::vec3(nan, 0, 0), glm::vec3(0, 0, 1), 5.0f},
                                                     {glm::vec3(0), glm::vec3(0, kInf, 0), 5.0f},
                                                     {glm::vec3(0, 0, 2e18f), glm::vec3(0, 0, -1), kInf},
                                                     {glm::vec3(0), glm::vec3(0, 0, 1), 5.0f},  // this one hits
                                                     {glm::vec3(0), glm::vec3(nan), 5.0f}};
    for (const int width : {1, 4, 8, 16}) {
        nm::bake::RayPacketMemory memory;
        poison(memory);
        std::vector<nm::bake::RayAnswer> answers(queries.size());
        scene.intersect(queries.data(), queries.size(), answers.data(), memory, width);
        for (std::size_t i = 0; i < queries.size(); ++i)
            EXPECT_EQ(answers[i].t < kInf, i == 3) << "width " << width << ", ray " << i;
    }
    nm::bake::RayScene::Hit hit;
    EXPECT_FALSE(scene.intersect(glm::vec3(0), glm::vec3(0, 0, 1), -1.0f, 5.0f, &hit));  // tnear < 0
    EXPECT_FALSE(scene.intersect(glm::vec3(0), glm::vec3(0, 0, 1), 6.0f, 5.0f, &hit));   // tnear > tfar
    EXPECT_TRUE(scene.intersect(glm::vec3(0), glm::vec3(0, 0, 1), 0.0f, 5.0f, &hit));
}

// The packet width follows the ISA Embree runs: NMKIT_EMBREE_CONFIG's isa= when given, else the CPU's best.
TEST(RayPackets, NativeWidthFollowsTheIsaEmbreeRuns) {
    const std::string config = nm::bake::embreeDeviceConfig();
    int expected = 0;
    if (config.find("isa=sse") != std::string::npos)
        expected = 4;
    else if (config.find("isa=avx512") != std::string::npos)
        expected = 16;
    else if (config.find("isa=avx") != std::string::npos)
        expected = 8;
    else if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512vl") &&
             __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512cd"))
        expected = 16;
    else if (__builtin_cpu_supports("avx"))
        expected = 8;
    else
        expected = 4;
    const nm::bake::RayScene scene(nm::test::flatPlane(0, 0, 1, 1));
    EXPECT_EQ(scene.packetWidth(), expected) << "NMKIT_EMBREE_CONFIG=\"" << config << "\"";
}

// 1x1 .. 3x2 maps with supersampling, occlusion and bent normals: most packet lanes are empty. Open sky
// gives occlusion exactly 1 and bent normals along the plane's normal; inside a closed sphere exactly 0.
TEST(RayPackets, TinyMapsBakeOcclusionAndBentNormalsExactly) {
    const nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1);
    const nm::Mesh open = nm::test::flatPlane(-50, -50, 51, 51, 0.0f, 3);
    nm::Mesh closed = nm::test::closedSphere(8, 20.0f, true);
    nm::test::appendMesh(closed, nm::test::flatPlane(-2, -2, 3, 3, 0.0f, 2));
    for (const auto& [w, h] : {std::pair{1, 1}, {2, 1}, {1, 2}, {2, 2}, {3, 1}, {3, 2}}) {
        for (const bool inside : {false, true}) {
            SCOPED_TRACE(std::to_string(w) + "x" + std::to_string(h) + (inside ? " inside a sphere" : " open sky"));
            nm::bake::BakeOptions s;
            s.width = w;
            s.height = h;
            s.space = nm::bake::Space::Object;
            s.samples = 5;
            s.occlusionRays = 69;
            s.bentRays = 69;
            nm::bake::Stats stats;
            const nm::bake::Maps maps = nm::bake::bake(low, inside ? closed : open, s, &stats);
            EXPECT_EQ(stats.misses, 0u);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    ASSERT_EQ(maps.coverage[static_cast<std::size_t>(y * w + x)], 1);
                    EXPECT_EQ(*maps.occlusion.at(x, y), inside ? 0.0f : 1.0f);
                    const float* n = maps.normals.at(x, y);
                    EXPECT_NEAR(n[2], 1.0f, 1e-6f);
                    if (!inside) {
                        const float* b = maps.bentNormals.at(x, y);
                        EXPECT_NEAR(std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]), 1.0f, 1e-5f);
                        EXPECT_GT(b[2], 0.98f);  // 69 cosine-weighted directions average close to the normal
                    }
                }
        }
    }
}

// A real scan at 512^2 with occlusion (this aborted inside Embree on AVX2 CPUs): every texel finite, the
// bunny's folds occluded, the open back not, and the same bytes on one thread and on all.
TEST(RayPackets, BunnyWithOcclusionAt512IsFiniteOccludedAndDeterministic) {
    NMKIT_REQUIRE_SHARED("models/stanford-bunny.obj");
    const auto dir = nm::test::scratchDir();
    const std::string inputs = nm::test::quote(nm::test::sharedData("models/bunny-low-4800.obj")) + " " +
                               nm::test::quote(nm::test::sharedData("models/stanford-bunny.obj"));
    for (const char* threads : {"1", "2"}) {
        const auto run =
            nm::test::runNmkit("bake " + inputs + " --size 512 --occlusion 69 --threads " + threads + " -o " +
                                   nm::test::quote(dir / (std::string("n") + threads + ".png")) + " --occlusion-out " +
                                   nm::test::quote(dir / (std::string("ao") + threads + ".png")),
                               dir);
        ASSERT_EQ(run.status, 0) << run.output();
    }
    EXPECT_EQ(nm::test::readBytes(dir / "n1.png"), nm::test::readBytes(dir / "n2.png"));
    EXPECT_EQ(nm::test::readBytes(dir / "ao1.png"), nm::test::readBytes(dir / "ao2.png"));
    const nm::Image ao = nm::readImage(dir / "ao2.png");
    ASSERT_EQ(ao.width, 512);
    std::size_t dark = 0, bright = 0;
    for (int y = 0; y < ao.height; ++y)
        for (int x = 0; x < ao.width; ++x) {
            const float v = ao.at(x, y)[0];
            ASSERT_TRUE(std::isfinite(v));
            dark += v < 0.5f;
            bright += v > 0.95f;
        }
    EXPECT_GT(dark, 1000u);     // ears, legs and the belly fold
    EXPECT_GT(bright, 20000u);  // the open back and the background
}

// A plane of 2 x 64 x 64 triangles stored twice (the same corners), the triangles in a shuffled order: every
// ray hits two triangles at exactly one distance. In the large layout the BVH is built on every thread and
// its leaves keep the copies in whatever order they were partitioned into; the rule must still report the
// lower index of the two, for single rays and every packet width.
TEST(RayPackets, EquidistantTrianglesGoToTheLowestIndexWhateverTheBvh) {
    constexpr int kQuads = 64;
    nm::Mesh plane;
    for (int y = 0; y <= kQuads; ++y)
        for (int x = 0; x <= kQuads; ++x) plane.positions.emplace_back(x / float(kQuads), y / float(kQuads), 0.0f);
    std::vector<std::array<std::uint32_t, 3>> triangles;
    for (int copy = 0; copy < 2; ++copy)
        for (int y = 0; y < kQuads; ++y)
            for (int x = 0; x < kQuads; ++x) {
                const std::uint32_t a = y * (kQuads + 1) + x, b = a + 1, c = a + kQuads + 1, d = c + 1;
                triangles.push_back({a, b, d});
                triangles.push_back({a, d, c});
            }
    // Shuffled (a fixed hash order), so that the lower index of a pair is the first copy as often as the second.
    std::vector<std::uint32_t> order(triangles.size());
    for (std::uint32_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [](std::uint32_t a, std::uint32_t b) {
        return nm::bake::hash32(a * 7919u + 13u) < nm::bake::hash32(b * 7919u + 13u);
    });
    std::vector<std::uint32_t> placeOf(order.size());
    for (std::uint32_t place = 0; place < order.size(); ++place) {
        placeOf[order[place]] = place;
        for (std::uint32_t corner : triangles[order[place]]) plane.indices.push_back(corner);
    }
    const std::size_t perCopy = triangles.size() / 2;
    for (const auto layout : {nm::bake::RayScene::Layout::Large, nm::bake::RayScene::Layout::Parallel}) {
        const nm::bake::RayScene scene(plane, layout);
        SCOPED_TRACE(layout == nm::bake::RayScene::Layout::Large ? "compact layout" : "standard layout");

        std::vector<nm::bake::RayQuery> queries;
        for (int i = 0; i < 4096; ++i) {
            // Inside a triangle, away from its edges, so each ray meets exactly the two copies.
            const int qx = i % kQuads, qy = (i / kQuads) % kQuads;
            const float fx = 0.2f + 0.6f * nm::bake::unitFloat(nm::bake::hash32(2 * i)), fy = 0.1f * fx;
            const glm::vec3 origin((qx + fx) / kQuads, (qy + fy) / kQuads, 1.0f);
            queries.push_back({origin, glm::vec3(0.0f, 0.0f, -1.0f), 2.0f});
        }
        std::size_t secondCopyWouldWin = 0;
        for (int width : {1, 4, 8, 16}) {
            nm::bake::RayPacketMemory memory;
            std::vector<nm::bake::RayAnswer> answers(queries.size());
            scene.intersect(queries.data(), queries.size(), answers.data(), memory, width);
            for (std::size_t i = 0; i < queries.size(); ++i) {
                ASSERT_NEAR(answers[i].t, 1.0f, 1e-6f) << "ray " << i;
                const std::uint32_t original = order[answers[i].triangle];
                const std::uint32_t twin = original < perCopy ? original + perCopy : original - perCopy;
                EXPECT_EQ(answers[i].triangle, std::min(placeOf[original], placeOf[twin]))
                    << "ray " << i << " in " << width << "-lane packets";
                if (placeOf[twin] < placeOf[original] || (placeOf[original] < placeOf[twin] && original >= perCopy))
                    ++secondCopyWouldWin;
            }
            nm::bake::RayScene::Hit hit;
            ASSERT_TRUE(scene.intersect(queries[7].origin, queries[7].direction, 0.0f, 2.0f, &hit));
            EXPECT_EQ(hit.triangle, answers[7].triangle);
        }
        EXPECT_GT(secondCopyWouldWin, 0u) << "the shuffle should put the second copy first for some pairs";
    }
}
