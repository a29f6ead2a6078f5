// Occlusion and bent normals against exact answers: an open plane, a closed box, a wall of known
// height beside a plane, and rays from inside a closed sphere.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "bake/baker.h"
#include "bake/sampling.h"
#include "bake_meshes.h"

namespace {

nm::bake::BakeOptions occlusionSettings(int size, int rays) {
    nm::bake::BakeOptions s;
    s.width = s.height = size;
    s.space = nm::bake::Space::Object;
    s.occlusionRays = rays;
    s.bentRays = rays;
    s.dilate = 0;
    return s;
}

// Ground y in [-1000, 1000], x in [-1000, 1]; a wall at x = 1 of height h running 2000 units along y.
nm::Mesh groundAndWall(float h) {
    nm::Mesh m = nm::test::flatPlane(-1000, -1000, 1, 1000);
    nm::Mesh wall;
    wall.positions = {{1, -1000, 0}, {1, 1000, 0}, {1, 1000, h}, {1, -1000, h}};
    wall.normals.assign(4, glm::vec3(-1, 0, 0));
    wall.indices = {0, 1, 2, 0, 2, 3};
    nm::test::appendMesh(m, wall);
    return m;
}

// Cosine-weighted visibility at distance d from an infinitely long wall of height h:
// 1 - F, with the view factor F = (1 - d / sqrt(d^2 + h^2)) / 2.
double wallClosedForm(double d, double h) { return 0.5 + 0.5 * d / std::sqrt(d * d + h * h); }

// RMS error against the closed form over a 16x16 map of the strip x in [0, 0.9].
double wallError(int rays, double* meanSigned = nullptr) {
    const float h = 0.5f;
    const nm::Mesh low = nm::test::flatPlane(0.0f, -0.45f, 0.9f, 0.45f);
    const nm::bake::Maps maps = nm::bake::bake(low, groundAndWall(h), occlusionSettings(16, rays));
    double sum2 = 0.0, sum = 0.0;
    for (int y = 0; y < 16; ++y)
        for (int x = 0; x < 16; ++x) {
            const double px = 0.9 * (x + 0.5) / 16.0;
            const double e = *maps.occlusion.at(x, y) - wallClosedForm(1.0 - px, h);
            sum2 += e * e;
            sum += e;
        }
    if (meanSigned) *meanSigned = sum / 256.0;
    return std::sqrt(sum2 / 256.0);
}

}  // namespace

TEST(BakeOcclusion, OpenPlaneIsExactlyOne) {
    const nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1);
    const nm::Mesh high = nm::test::flatPlane(-50, -50, 51, 51, 0.0f, 3);
    nm::bake::Stats stats;
    const nm::bake::Maps maps = nm::bake::bake(low, high, occlusionSettings(32, 149), &stats);
    for (float v : maps.occlusion.pixels) ASSERT_EQ(v, 1.0f);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) EXPECT_NEAR(maps.bentNormals.at(x, y)[2], 1.0f, 0.02f);
    EXPECT_EQ(stats.escapedRays, stats.occlusionRays);
    EXPECT_EQ(stats.occlusionRays, 32u * 32u * 149u);
}

TEST(BakeOcclusion, InsideClosedBoxIsExactlyZeroAndNothingEscapes) {
    const nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1);
    nm::Mesh high = nm::test::flatPlane(-0.5f, -0.5f, 1.5f, 1.5f, -0.1f);
    nm::test::appendMesh(high, nm::test::closedBox({-1, -1, -1}, {2, 2, 1}));
    nm::bake::Stats stats;
    const nm::bake::Maps maps = nm::bake::bake(low, high, occlusionSettings(32, 261), &stats);
    for (float v : maps.occlusion.pixels) ASSERT_EQ(v, 0.0f);
    EXPECT_EQ(stats.escapedRays, 0u);
    EXPECT_EQ(stats.hits, 32u * 32u);
    // No ray escapes: the bent normal falls back to the surface normal.
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 32; ++x) EXPECT_FLOAT_EQ(maps.bentNormals.at(x, y)[2], 1.0f);
}

TEST(BakeOcclusion, PlaneBesideWallMatchesClosedForm) {
    double bias = 0.0;
    const double rms = wallError(581, &bias);
    EXPECT_LT(rms, 0.01);
    EXPECT_LT(std::abs(bias), 0.004);
}

TEST(BakeOcclusion, ErrorFallsAsRaysRise) {
    const double e16 = wallError(16), e64 = wallError(64), e256 = wallError(256);
    // Independent random rays would have an RMS error of sqrt(p (1 - p) / N) over the same texels.
    double variance = 0.0;
    for (int x = 0; x < 16; ++x) {
        const double p = wallClosedForm(1.0 - 0.9 * (x + 0.5) / 16.0, 0.5);
        variance += p * (1.0 - p) / 16.0;
    }
    const double random64 = std::sqrt(variance / 64.0);
    std::printf("  wall RMS error: 16 rays %.4f, 64 rays %.4f, 256 rays %.4f (independent random rays at 64: %.4f)\n",
                e16, e64, e256, random64);
    EXPECT_LT(e64, e16);
    EXPECT_LT(e256, e64);
    // Random rays would need more than 5x the rays for our error at 64 (their error falls as 1/sqrt(N)).
    EXPECT_LT(e64, random64 / std::sqrt(5.0));
}

TEST(BakeOcclusion, BentNormalLeansAwayFromWall) {
    const nm::Mesh low = nm::test::flatPlane(0.0f, -0.45f, 0.9f, 0.45f);
    const nm::bake::Maps maps = nm::bake::bake(low, groundAndWall(0.5f), occlusionSettings(8, 261));
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            const float* b = maps.bentNormals.at(x, y);
            EXPECT_LT(b[0], -0.01f) << x << "," << y;  // away from the wall at +X
            EXPECT_NEAR(b[0] * b[0] + b[1] * b[1] + b[2] * b[2], 1.0f, 1e-5f);
        }
}

// Hits on the inside of a closed sphere (normals inwards): every hemisphere ray must hit the sphere.
TEST(BakeOcclusion, RaysFromInsideClosedSphereNeverEscape) {
    const nm::Mesh low = nm::test::flatPlane(-0.3f, -0.3f, 0.3f, 0.3f);
    const nm::Mesh high = nm::test::closedSphere(24, 1.0f, true);
    nm::bake::BakeOptions s = occlusionSettings(48, 581);
    s.bentRays = 0;
    nm::bake::Stats stats;
    const nm::bake::Maps maps = nm::bake::bake(low, high, s, &stats);
    EXPECT_EQ(stats.hits, 48u * 48u);
    EXPECT_EQ(stats.escapedRays, 0u) << "of " << stats.occlusionRays;
    for (float v : maps.occlusion.pixels) ASSERT_EQ(v, 0.0f);
}

// The table-driven directions are the sine/cosine formula's, and cosine-weighted: over the whole set,
// E[z] = 2/3 and E[x] = E[y] = 0 (up to the set's own quadrature error).
TEST(HemispherePattern, EqualsTheTrigonometricFormulaForEveryRotation) {
    const std::vector<glm::vec2> points = nm::bake::hammersley(261);
    const nm::bake::HemispherePattern pattern(points);
    ASSERT_EQ(pattern.size(), points.size());
    double worst = 0.0;
    for (std::uint32_t texel = 0; texel < 64; ++texel) {
        const float shift1 = nm::bake::unitFloat(nm::bake::hash32(2 * texel)), shift2 = nm::bake::unitFloat(nm::bake::hash32(2 * texel + 1));
        const auto rotation = nm::bake::HemispherePattern::rotation(shift1, shift2);
        glm::dvec3 mean(0.0);
        std::vector<float> x(points.size()), y(points.size()), z(points.size());
        pattern.locals(rotation, x.data(), y.data(), z.data());
        for (std::size_t k = 0; k < points.size(); ++k) {
            const glm::vec3 fast = pattern.local(k, rotation);
            EXPECT_EQ(x[k], fast.x);  // bit for bit: the traced directions are local()'s
            EXPECT_EQ(y[k], fast.y);
            EXPECT_EQ(z[k], fast.z);
            const glm::vec3 exact = nm::bake::cosineHemisphere(nm::bake::rotate01(points[k].x, shift1),
                                                               nm::bake::rotate01(points[k].y, shift2));
            worst = std::max(worst, double(glm::length(fast - exact)));
            EXPECT_GT(fast.z, 0.0f);
            EXPECT_NEAR(glm::length(fast), 1.0f, 1e-6f);
            mean += glm::dvec3(fast);
        }
        mean /= double(points.size());
        EXPECT_NEAR(mean.z, 2.0 / 3.0, 2e-3) << "texel " << texel;
        EXPECT_NEAR(mean.x, 0.0, 1e-2) << "texel " << texel;
        EXPECT_NEAR(mean.y, 0.0, 1e-2) << "texel " << texel;
    }
    EXPECT_LT(worst, 2e-6);
}

// The four-lane path against local() bit for bit for every tail length (sets of 4m + 0..3), including a
// radial value whose shifted sum rounds to exactly 1.0f: rotate01 makes it 0, so the direction is +Z.
TEST(HemispherePattern, FourLanesEqualTheDefinitionForEveryTailAndTheRoundingEdge) {
    const float justBelowOne = std::nextafter(1.0f, 0.0f);  // 1 - 2^-24
    const float shift1 = std::ldexp(1.0f, -25);               // the sum is 1 - 2^-25: rounds (to even) to 1
    ASSERT_EQ(justBelowOne + shift1, 1.0f);
    for (std::size_t count : {1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 9u}) {
        std::vector<glm::vec2> points = nm::bake::hammersley(static_cast<int>(count));
        points.back().x = justBelowOne;  // the last lane: in the tail unless count is a multiple of 4
        const nm::bake::HemispherePattern pattern(points);
        for (const float shift : {shift1, 0.0f, 0.37f, std::nextafter(1.0f, 0.0f)}) {
            const auto rotation = nm::bake::HemispherePattern::rotation(shift, 0.61f);
            std::vector<float> x(count, -9.0f), y(count, -9.0f), z(count, -9.0f);
            pattern.locals(rotation, x.data(), y.data(), z.data());
            for (std::size_t k = 0; k < count; ++k) {
                const glm::vec3 d = pattern.local(k, rotation);
                EXPECT_EQ(x[k], d.x) << count << " points, shift " << shift << ", k " << k;
                EXPECT_EQ(y[k], d.y) << count << " points, shift " << shift << ", k " << k;
                EXPECT_EQ(z[k], d.z) << count << " points, shift " << shift << ", k " << k;
                EXPECT_GT(z[k], 0.0f);
            }
            if (shift == shift1) {
                EXPECT_EQ(z[count - 1], 1.0f) << "u1 + shift rounds to 1: rotate01 gives 0, the direction is +Z";
                EXPECT_EQ(x[count - 1], 0.0f);
            }
        }
    }
}
