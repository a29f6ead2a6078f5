// --target-error's calibration (framework/bake/calibrate.h) on an analytic heightfield: the pipeline's
// own low-poly maker (simplify -> unwrap -> MikkTSpace) over a grid whose exact normal is known, so the
// chosen configuration's error can be measured independently: at other points, on the exact surface,
// against the exact normal, through a full bake written to 8 bits.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bake/baker.h"
#include "bake/calibrate.h"
#include "bake_meshes.h"
#include "core/error.h"
#include "geometry/mikktspace_tangents.h"
#include "geometry/simplify.h"
#include "geometry/uv_atlas.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

constexpr double kTau = 6.283185307179586;

// Broad hills (the low-poly must follow them) plus fine ripples (the map must resolve them).
double heightAt(double x, double y) {
    return 0.06 * std::sin(kTau * 2.0 * x) * std::cos(kTau * 1.5 * y) + 0.004 * std::sin(kTau * 9.0 * x + 1.0) * std::sin(kTau * 7.0 * y);
}
glm::dvec2 gradientAt(double x, double y) {
    return {0.06 * kTau * 2.0 * std::cos(kTau * 2.0 * x) * std::cos(kTau * 1.5 * y) +
                0.004 * kTau * 9.0 * std::cos(kTau * 9.0 * x + 1.0) * std::sin(kTau * 7.0 * y),
            -0.06 * kTau * 1.5 * std::sin(kTau * 2.0 * x) * std::sin(kTau * 1.5 * y) +
                0.004 * kTau * 7.0 * std::sin(kTau * 9.0 * x + 1.0) * std::cos(kTau * 7.0 * y)};
}
glm::dvec3 exactNormal(double x, double y) {
    const glm::dvec2 g = gradientAt(x, y);
    return glm::normalize(glm::dvec3(-g.x, -g.y, 1.0));
}

const nm::Mesh& high() {
    static const nm::Mesh mesh = nm::test::gridMesh(
        160, 160, 0, 0, 1, 1, [](float x, float y) { return static_cast<float>(heightAt(x, y)); },
        [](float x, float y) { return glm::vec3(exactNormal(x, y)); });
    return mesh;
}

const nm::bake::PreparedHigh& preparedHigh() {
    static const nm::bake::PreparedHigh prepared(high());
    return prepared;
}

// What nmkit pipeline does for a budget and a size, cached like its own maker.
std::shared_ptr<const nm::Mesh> makeLow(std::size_t triangles, int size) {
    static std::map<std::pair<std::size_t, int>, std::shared_ptr<const nm::Mesh>> cache;
    auto& slot = cache[{triangles, size}];
    if (!slot) {
        nm::SimplifyOptions s;
        s.targetTriangles = triangles;
        s.lockBorders = false;  // else the grid's border edges alone outnumber the smaller budgets
        nm::UnwrapOptions u;
        u.size = size;
        u.padding = 2;
        auto low = std::make_shared<nm::Mesh>(nm::unwrap(nm::simplify(high(), s).mesh, u).mesh);
        nm::computeMikkTSpaceTangents(*low);
        slot = low;
    }
    return slot;
}

nm::bake::BakeOptions settings() {
    nm::bake::BakeOptions s;
    s.space = nm::bake::Space::Tangent;
    s.tangents = nm::TangentConvention::MikkTSpace;  // as nmkit pipeline bakes
    s.dilate = 2;
    return s;
}

nm::bake::CalibrationOptions options(double target) {
    nm::bake::CalibrationOptions o;
    o.targetDegrees = target;
    o.triangles = {60, 250, 1000};
    o.sizes = {32, 64, 128};
    o.samples = {1, 5};
    o.error.points = 1024;
    return o;
}

bool cheaper(const nm::bake::Candidate& a, const nm::bake::Candidate& b) {
    return a.gpuBytes != b.gpuBytes ? a.gpuBytes < b.gpuBytes : a.bakeRays < b.bakeRays;
}

// Moeller-Trumbore: the line origin + t dir (t of either sign) against one triangle.
bool lineHits(const glm::dvec3& o, const glm::dvec3& d, const glm::dvec3& a, const glm::dvec3& b, const glm::dvec3& c,
              double* t, glm::dvec3* bary) {
    const glm::dvec3 e1 = b - a, e2 = c - a, p = glm::cross(d, e2);
    const double det = glm::dot(e1, p);
    if (std::abs(det) < 1e-14) return false;
    const glm::dvec3 s = o - a;
    const double u = glm::dot(s, p) / det;
    const glm::dvec3 q = glm::cross(s, e1);
    const double v = glm::dot(d, q) / det;
    if (u < -1e-9 || v < -1e-9 || u + v > 1.0 + 1e-9) return false;
    *t = glm::dot(e2, q) / det;
    *bary = {1.0 - u - v, u, v};
    return true;
}

// The finished asset's error against the exact surface: area-weighted mean angle at a regular jittered
// grid of surface points (not the calibration's points), the map quantised to 8 bits, bilinear with
// repeat wrap, decoded with the interpolated MikkTSpace frame (B = sign * N x T) as the renderer does.
double independentError(const nm::Mesh& low, const nm::bake::Maps& maps) {
    double sum = 0.0, weights = 0.0;
    const int n = 48;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const double x = (i + 0.5 + 0.3 * std::sin(i * 7.1 + j)) / n, y = (j + 0.5 + 0.3 * std::cos(j * 5.3 + i)) / n;
            const glm::dvec3 p(x, y, heightAt(x, y)), truth = exactNormal(x, y);
            const double area = 1.0 / truth.z;  // sqrt(1 + |grad h|^2)
            double best = 1e30;
            std::size_t tri = 0;
            glm::dvec3 bary(0.0);
            for (std::size_t t = 0; t < low.triangleCount(); ++t) {
                const std::uint32_t* v = &low.indices[3 * t];
                double tt;
                glm::dvec3 bb;
                if (lineHits(p, truth, low.positions[v[0]], low.positions[v[1]], low.positions[v[2]], &tt, &bb) && std::abs(tt) < best) {
                    best = std::abs(tt);
                    tri = t;
                    bary = bb;
                }
            }
            double angle = 90.0;
            if (best < 0.02 * std::sqrt(3.0)) {  // 2 % of the bounding-box diagonal, as documented
                const std::uint32_t* v = &low.indices[3 * tri];
                glm::dvec2 uv(0.0);
                glm::dvec3 nrm(0.0);
                glm::dvec4 tan(0.0);
                for (int k = 0; k < 3; ++k) {
                    uv += bary[k] * glm::dvec2(low.uvs[v[k]]);
                    nrm += bary[k] * glm::dvec3(low.normals[v[k]]);
                    tan += bary[k] * glm::dvec4(low.tangents[v[k]]);
                }
                const double fx = uv.x * maps.width - 0.5, fy = (1.0 - uv.y) * maps.height - 0.5;
                const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
                glm::dvec3 m(0.0);
                for (int k = 0; k < 4; ++k) {
                    const int tx = ((x0 + (k & 1)) % maps.width + maps.width) % maps.width;
                    const int ty = ((y0 + (k >> 1)) % maps.height + maps.height) % maps.height;
                    const double w = ((k & 1) ? fx - x0 : 1.0 - (fx - x0)) * ((k >> 1) ? fy - y0 : 1.0 - (fy - y0));
                    const bool covered = maps.coverage[static_cast<std::size_t>(ty) * maps.width + tx] != 0;
                    const float* value = maps.normals.at(tx, ty);
                    for (int c = 0; c < 3; ++c) {
                        const double raw = covered ? value[c] : (c == 2 ? 1.0 : 0.0);
                        const double byte = std::round(std::clamp(raw * 0.5 + 0.5, 0.0, 1.0) * 255.0);
                        m[c] += w * (byte / 255.0 * 2.0 - 1.0);
                    }
                }
                m = glm::normalize(m);
                // The MikkTSpace decode: N and T as interpolated, not renormalised.
                const glm::dvec3 N = nrm, T = glm::dvec3(tan), B = (tan.w < 0.0 ? -1.0 : 1.0) * glm::cross(N, T);
                const glm::dvec3 shown = glm::normalize(m.x * T + m.y * B + m.z * N);
                angle = std::acos(std::clamp(glm::dot(shown, truth), -1.0, 1.0)) * 57.29577951308232;
            }
            sum += area * angle;
            weights += area;
        }
    return sum / weights;
}

TEST(Calibrate, TighterTargetNeverPicksCheaper) {
    std::vector<nm::bake::Candidate> chosen;
    for (double target : {20.0, 6.0, 3.0, 2.0, 1.5, 1.0, 0.7, 0.5}) {
        const nm::bake::Calibration c = nm::bake::calibrate(preparedHigh(), makeLow, settings(), options(target));
        std::printf("  target %.2f deg -> %zu triangles, %d^2, %d samples: %.3f deg (bound %.3f)%s, %zu candidates\n", target,
                    c.chosen.triangles, c.chosen.size, c.chosen.samples, c.chosen.error.meanDegrees,
                    c.chosen.error.upperDegrees, c.reached ? "" : " NOT reached", c.candidates.size());
        // The choice is the first candidate in cost order under the target: everything before it failed.
        for (std::size_t i = 0; i + 1 < c.candidates.size(); ++i) {
            EXPECT_GE(c.candidates[i].error.upperDegrees, target) << c.report;
            EXPECT_FALSE(cheaper(c.candidates[i + 1], c.candidates[i])) << "candidates out of cost order\n" << c.report;
        }
        if (c.reached) {
            EXPECT_LT(c.chosen.error.upperDegrees, target);
        }
        if (!chosen.empty()) {
            EXPECT_FALSE(cheaper(c.chosen, chosen.back())) << c.report;
        }
        chosen.push_back(c.chosen);
    }
    // Not vacuous: the targets span several configurations, the cheapest and a costly one among them.
    EXPECT_LT(chosen.front().gpuBytes, chosen.back().gpuBytes);
    EXPECT_EQ(chosen.front().triangles, makeLow(60, 32)->triangleCount());
}

TEST(Calibrate, ChosenConfigurationMeetsTargetAgainstAnalyticTruth) {
    for (double target : {3.0, 1.5, 1.0}) {
        const nm::bake::Calibration c = nm::bake::calibrate(preparedHigh(), makeLow, settings(), options(target));
        ASSERT_TRUE(c.reached) << c.report;
        nm::bake::BakeOptions s = settings();
        s.width = s.height = c.chosen.size;
        s.samples = c.chosen.samples;
        const nm::bake::Maps maps = nm::bake::bake(*c.chosenLow, high(), s);
        const double measured = independentError(*c.chosenLow, maps);
        std::printf("  target %.2f deg: chose %zu triangles, %d^2, %d samples (estimate %.3f, bound %.3f); exact truth %.3f deg\n",
                    target, c.chosen.triangles, c.chosen.size, c.chosen.samples, c.chosen.error.meanDegrees,
                    c.chosen.error.upperDegrees, measured);
        EXPECT_LT(measured, target) << c.report;
        // The estimate tracks the truth (the high-poly grid's own normals are exact at its vertices).
        EXPECT_NEAR(measured, c.chosen.error.meanDegrees, 0.15 * target) << c.report;
    }
}

// The calibration bakes only the texels the probe's bilinear taps read (plus the first dilation ring);
// the error must be the one a full bake gives at the same points.
TEST(Calibrate, SparseBakeGivesTheFullBakesError) {
    const nm::bake::CalibrationOptions o = options(1e-3);
    const nm::bake::Calibration c = nm::bake::calibrate(preparedHigh(), makeLow, settings(), o);
    ASSERT_EQ(c.candidates.size(), 18u);
    for (const nm::bake::Candidate& candidate : c.candidates) {
        if (candidate.samples != 5) continue;
        const auto low = makeLow(candidate.budget, candidate.size);
        nm::bake::BakeOptions s = settings();
        s.width = s.height = candidate.size;
        s.samples = candidate.samples;
        const nm::bake::Maps maps = nm::bake::bake(*low, high(), s);
        const nm::bake::ErrorProbe probe = nm::bake::probeLowPoly(preparedHigh().mesh(), *low, o.error);
        const nm::bake::AssetError full = nm::bake::measureAssetError(*low, probe, maps, s.space, s.tangents, 255);
        EXPECT_NEAR(full.meanDegrees, candidate.error.meanDegrees, 1e-3)
            << candidate.triangles << " triangles at " << candidate.size;
        EXPECT_EQ(full.points, candidate.error.points);
    }
}

TEST(Calibrate, UnreachableTargetSaysSoAndPicksTheLowestError) {
    const nm::bake::Calibration c = nm::bake::calibrate(preparedHigh(), makeLow, settings(), options(0.01));
    EXPECT_FALSE(c.reached);
    EXPECT_EQ(c.candidates.size(), 18u);  // every candidate was tried
    for (const nm::bake::Candidate& other : c.candidates) EXPECT_LE(c.chosen.error.upperDegrees, other.error.upperDegrees);
    EXPECT_NE(c.report.find("target 0.01 deg NOT reached by any of the 18 candidates"), std::string::npos) << c.report;
    EXPECT_FALSE(nlohmann::json::parse(c.json())["reached"].get<bool>());
}

TEST(Calibrate, OcclusionRaysFallWithTheTargetAndTighterNeedsMore) {
    nm::bake::BakeOptions s = settings();
    s.occlusionRays = s.bentRays = 1;  // asked for; the calibration chooses the count
    int previous = 0;
    for (double rmse : {0.2, 0.05, 0.02, 0.01}) {
        nm::bake::CalibrationOptions o = options(3.0);
        o.rays = {8, 32, 128, 512};
        o.referenceRays = 2048;
        o.rayTexels = 128;
        o.targetOcclusionRmse = rmse;
        const nm::bake::Calibration c = nm::bake::calibrate(preparedHigh(), makeLow, s, o);
        std::printf("  occlusion RMSE %.3f -> %d rays%s\n", rmse, c.chosenRays, c.raysReached ? "" : " (not reached)");
        EXPECT_GE(c.chosenRays, previous) << c.report;
        for (std::size_t i = 0; i + 1 < c.rayCandidates.size(); ++i)
            EXPECT_TRUE(c.rayCandidates[i].occlusionRmse >= rmse || c.rayCandidates[i].bentMeanDegrees >= 3.0) << c.report;
        if (c.raysReached) {
            EXPECT_LT(c.rayCandidates.back().occlusionRmse, rmse) << c.report;
        }
        previous = c.chosenRays;
    }
    EXPECT_GT(previous, 8);
}

TEST(Calibrate, RejectsNonPositiveTarget) {
    EXPECT_THROW(nm::bake::calibrate(preparedHigh(), makeLow, settings(), options(0.0)), nm::Error);
    EXPECT_THROW(nm::bake::calibrate(preparedHigh(), makeLow, settings(), options(-1.0)), nm::Error);
}

// nmkit bake --target-error with a given low-poly: the map size and samples are chosen, each candidate
// printed, one line says why; --json carries it.
TEST(Calibrate, BakeCommandReportsItsChoice) {
    const auto dir = nm::test::scratchDir();
    nm::Mesh low = *makeLow(1000, 128);
    nm::writeMesh(dir / "low.obj", low);
    nm::writeMesh(dir / "high.obj", high());
    const std::string args = "bake " + (dir / "low.obj").string() + " " + (dir / "high.obj").string() +
                             " --target-error 1.5 -o " + (dir / "n.png").string();
    const nm::test::CliResult r = nm::test::runNmkit(args, dir);
    ASSERT_EQ(r.status, 0) << r.stderrText;
    EXPECT_NE(r.stderrText.find("128^2, 1 sample/texel"), std::string::npos) << r.stderrText;
    const std::size_t chose = r.stderrText.find("chose 1000 triangles, ");
    ASSERT_NE(chose, std::string::npos) << r.stderrText;
    EXPECT_NE(r.stderrText.find("under 1.5 deg", chose), std::string::npos) << r.stderrText;

    const nm::test::CliResult j = nm::test::runNmkit(args + " --json", dir);
    ASSERT_EQ(j.status, 0) << j.stderrText;
    const nlohmann::json json = nlohmann::json::parse(j.stdoutText);
    EXPECT_TRUE(json["calibration"]["reached"].get<bool>()) << j.stdoutText;
    EXPECT_EQ(json["calibration"]["why"].get<std::string>().rfind("chose 1000 triangles", 0), 0u) << j.stdoutText;
}

}  // namespace

namespace {

// nmkit pipeline --target-error with the triangle budget given: the map size is chosen, the asset is
// written at it, and --json nests the stage timings beside the calibration and the finished asset's check.
TEST(Calibrate, PipelineCommandChoosesTheMapSize) {
    const auto dir = nm::test::scratchDir();
    nm::writeMesh(dir / "high.obj", high());
    const nm::test::CliResult r = nm::test::runNmkit("pipeline " + (dir / "high.obj").string() +
                                                         " --triangles 2000 --calibration-points 1024 --target-error 0.4 --json -o " +
                                                         (dir / "a.gltf").string(), dir);
    ASSERT_EQ(r.status, 0) << r.stderrText;
    const nlohmann::ordered_json json = nlohmann::ordered_json::parse(r.stdoutText);
    ASSERT_TRUE(json.contains("stages") && json.contains("calibration")) << r.stdoutText;
    EXPECT_EQ(json["stages"].begin().key(), "read") << r.stdoutText;
    EXPECT_TRUE(json["stages"].contains("calibrate")) << r.stdoutText;
    const nlohmann::ordered_json& calibration = json["calibration"];
    EXPECT_TRUE(calibration["reached"].get<bool>()) << r.stdoutText;
    EXPECT_EQ(calibration.begin().key(), "reached");
    EXPECT_TRUE(calibration["chosen"].contains("triangles")) << r.stdoutText;
    EXPECT_TRUE(calibration.contains("final_mean_degrees")) << r.stdoutText;
    // 128^2 is too coarse for 0.4 deg on this field; the written normal map has the chosen size.
    const int size = calibration["chosen"]["size"].get<int>();
    EXPECT_GT(size, 128) << r.stdoutText;
    EXPECT_EQ(nm::readImage(dir / "a_normal.png").width, size);
}

}  // namespace
