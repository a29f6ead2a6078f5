// nmkit bake's options, one case each: the command with the option and again without it (or with its
// counterpart), checking the difference the option promises on flat layers whose answers are known,
// an analytic heightfield, or a small procedural ring; then nmkit pipeline's --occlusion auto and
// --target-occlusion-error, and 1- and 2-texel bakes of a real scan.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bake_meshes.h"
#include "io/gltf.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "layer_meshes.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

using nm::test::Layer;
using nm::test::layers;
using nm::test::quote;

// A layer under and one over the low plane, at different distances: the closest hit is the one below.
const Layer kBelow{-0.1f, nm::test::tilted(30, 0)}, kAbove{0.3f, nm::test::tilted(30, 90)};

enum class Input { BelowAndAbove, Rules, Ties, Distance, Chart, Sines, Ring };

// LOW and HIGH as written into the case's folder.
struct Inputs {
    std::filesystem::path low, high;
};

Inputs writeInputs(Input input, const std::filesystem::path& dir) {
    Inputs in{dir / "low.obj", dir / "high.obj"};
    if (input == Input::Ring) {
        // As scripts/memcheck.sh: a small ring, simplified and unwrapped by nmkit itself.
        in.high = dir / "high.ply";
        for (const std::string& step :
             {"generate embossed-ring --around 96 --tube 32 -o " + quote(in.high),
              "simplify " + quote(in.high) + " -o " + quote(dir / "plain.obj") + " --triangles 400",
              "unwrap " + quote(dir / "plain.obj") + " -o " + quote(in.low) + " --size 64 --padding 2"}) {
            const auto run = nm::test::runNmkit(step, dir);
            EXPECT_EQ(run.status, 0) << step << "\n" << run.output();
        }
        return in;
    }
    nm::Mesh low = nm::test::lowPlane(), high;
    switch (input) {
        case Input::BelowAndAbove: {
            high = layers({kBelow, kAbove});
            // A cage half a unit out, triangle for triangle the low plane's: rays from it meet the layer above first.
            nm::Mesh cage = nm::test::lowPlane();
            for (auto& p : cage.positions) p.z = 0.5f;
            nm::writeMesh(dir / "cage.obj", cage);
            break;
        }
        case Input::Rules: high = layers({nm::test::kNear, nm::test::kFar, nm::test::kBehindFlat, nm::test::kBehindFar}); break;
        case Input::Ties: high = layers({nm::test::kTieFront, nm::test::kTieBehind}); break;
        case Input::Distance: high = layers({kAbove}); break;
        case Input::Chart:
            low = nm::test::lowPlane(0.3f, 0.7f);  // one chart in the middle, the rest gutter
            high = layers({{0.1f, {0, 0, 1}}});
            break;
        case Input::Sines: {
            const nm::test::SineField field;
            high = nm::test::gridMesh(
                128, 128, -0.05f, -0.05f, 1.05f, 1.05f, [&](float x, float y) { return field.height(x, y); },
                [&](float x, float y) { return field.normal(x, y); });
            break;
        }
        case Input::Ring: break;
    }
    nm::writeMesh(in.low, low);
    nm::writeMesh(in.high, high);
    return in;
}

// One nmkit bake (with --json) and what it wrote.
struct Bake {
    nm::test::CliResult run;
    std::filesystem::path output;
    nm::Image image;
    std::string json;
};

// A whole number from `nmkit bake --json`'s object (-1 when it lacks the key).
long long jsonNumber(const std::string& json, const std::string& key) {
    const nlohmann::json parsed = nlohmann::json::parse(json);
    return parsed.contains(key) ? parsed[key].get<long long>() : -1;
}

// The ray count the calibration chose (-1 without a calibration).
long long calibratedRays(const std::string& json) {
    const nlohmann::json parsed = nlohmann::json::parse(json);
    return parsed.contains("calibration") ? parsed["calibration"]["rays"].get<long long>() : -1;
}

// `options` may name files in the case's folder as @/NAME.
std::string inFolder(std::string options, const std::filesystem::path& dir) {
    for (std::size_t at; (at = options.find("@/")) != std::string::npos;) options.replace(at, 1, dir.string());
    return options;
}

Bake runBake(const Inputs& in, const std::string& options, const std::filesystem::path& dir, const std::string& name) {
    Bake b;
    b.output = dir / (name + ".png");
    b.run = nm::test::runNmkit("bake " + quote(in.low) + " " + quote(in.high) + " -o " + quote(b.output) + " --json " +
                                   inFolder(options, dir),
                               dir);
    b.json = b.run.stdoutText;
    if (b.run.status == 0 && std::filesystem::exists(b.output)) b.image = nm::readImage(b.output);
    return b;
}

using nm::test::decoded;
using nm::test::worstAngle;

// The square of texels holding the chart's +Z (blue 1) against the object-space background (0.5).
int filledSide(const nm::Image& image, int* count) {
    int x0 = image.width, x1 = -1;
    *count = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            if (image.at(x, y)[2] > 0.75f) {
                ++*count;
                x0 = std::min(x0, x), x1 = std::max(x1, x);
            }
    return x1 - x0 + 1;
}

// The share of texels with 0 < alpha < 1 whose 16-bit alpha is k / rays for a whole k.
double shareOnRayGrid(const nm::Image& image, int rays) {
    int partial = 0, onGrid = 0;
    for (std::size_t i = 3; i < image.pixels.size(); i += 4) {
        const double a = image.pixels[i];
        if (a <= 0.0 || a >= 1.0) continue;
        ++partial;
        const double k = a * rays;
        if (std::abs(k - std::round(k)) <= rays * 0.51 / 65535.0) ++onGrid;
    }
    return partial ? static_cast<double>(onGrid) / partial : 0.0;
}

double alphaRms(const nm::Image& a, const nm::Image& b) {
    double sum = 0.0;
    int n = 0;
    for (std::size_t i = 3; i < a.pixels.size(); i += 4, ++n) sum += (a.pixels[i] - b.pixels[i]) * (a.pixels[i] - b.pixels[i]);
    return std::sqrt(sum / std::max(1, n));
}

using Check = std::function<void(const Bake& with, const Bake& base)>;

struct OptionCase {
    const char* name;
    std::string options, baseOptions;
    Input input;
    Check check;
};

void PrintTo(const OptionCase& c, std::ostream* os) { *os << "'" << c.options << "' against '" << c.baseOptions << "'"; }

// Every texel from the layer `with`, where the run compared with took `base`.
Check layerChosen(Layer with, Layer base) {
    return [=](const Bake& w, const Bake& b) {
        EXPECT_LT(worstAngle(w.image, with.normal), 1.0) << "every texel from the layer at z = " << with.z;
        EXPECT_LT(worstAngle(b.image, base.normal), 1.0) << "without it, the layer at z = " << base.z;
    };
}

// As layerChosen, and the displacement is the chosen layer's height: its size is --json's
// displacement_range, its sign the PNG's 0.5 + d / (2 max|d|), 1 or 0 everywhere.
Check layerAndDistance(Layer with, Layer base) {
    return [=](const Bake& w, const Bake& b) {
        layerChosen(with, base)(w, b);
        for (const auto& [bake, z] : {std::pair{&w, with.z}, std::pair{&b, base.z}}) {
            const nlohmann::json parsed = nlohmann::json::parse(bake->json);
            ASSERT_TRUE(parsed.contains("displacement_range")) << bake->json;
            EXPECT_NEAR(parsed["displacement_range"].get<double>(), std::abs(z), 1e-5) << bake->json;
            const nm::Image d = nm::readImage(bake->output.parent_path() / (bake->output.stem().string() + "_disp.png"));
            for (float v : d.pixels) ASSERT_EQ(v, z > 0.0f ? 1.0f : 0.0f) << "displacement " << z;
        }
    };
}

// The chart touches texels 19 ... 44 (uv 0.3 ... 0.7 at (x + 0.5) / 64): 26 a side, grown by `rings`.
Check gutter(int rings) {
    return [=](const Bake& w, const Bake& b) {
        int count = 0, baseCount = 0;
        const int side = filledSide(w.image, &count);
        EXPECT_EQ(side, 26 + 2 * rings);
        EXPECT_EQ(count, side * side) << "filled solid";
        EXPECT_EQ(filledSide(b.image, &baseCount), 26 + 2 * 10) << "the default fills 10";
        EXPECT_EQ(jsonNumber(w.json, "dilated_texels"), side * side - 26 * 26) << w.json;
    };
}

// The map is W x H and every texel the exact normal at uv ((x + 0.5) / W, 1 - (y + 0.5) / H).
Check mapSize(int width, int height) {
    return [=](const Bake& w, const Bake& b) {
        ASSERT_EQ(w.image.width, width);
        ASSERT_EQ(w.image.height, height);
        EXPECT_EQ(b.image.width, 16) << "the run compared with is 16 x 16";
        const nm::test::SineField field;
        double mean = 0.0, worst = 0.0;
        for (int y = 0; y < height; ++y)
            for (int x = 0; x < width; ++x) {
                const float u = (x + 0.5f) / width, v = 1.0f - (y + 0.5f) / height;
                const double e = nm::test::angleDegrees(decoded(w.image, x, y), field.normal(u, v));
                mean += e / (width * height);
                worst = std::max(worst, e);
            }
        EXPECT_LT(mean, 0.4) << "8-bit steps and the 128^2 grid";
        EXPECT_LT(worst, 1.0);
    };
}

const std::vector<OptionCase>& optionCases() {
    static const std::vector<OptionCase> cases = {
        {"cage", "--space object --cage @/cage.obj --displacement-out @/with_disp.png",
         "--space object --displacement-out @/base_disp.png", Input::BelowAndAbove, layerAndDistance(kAbove, kBelow)},
        {"extrusion", "--space object --extrusion 0.5 --displacement-out @/with_disp.png",
         "--space object --displacement-out @/base_disp.png", Input::BelowAndAbove, layerAndDistance(kAbove, kBelow)},
        {"front_only", "--space object --front-only", "--space object", Input::BelowAndAbove, layerChosen(kAbove, kBelow)},
        {"dilate_0", "--space object --size 64 --dilate 0", "--space object --size 64", Input::Chart, gutter(0)},
        {"dilate_3", "--space object --size 64 --dilate 3", "--space object --size 64", Input::Chart, gutter(3)},
        {"hit_closest", "--space object --hit closest", "--space object --hit furthest", Input::Rules,
         layerChosen(nm::test::kNear, nm::test::kBehindFar)},
        {"hit_furthest", "--space object --hit furthest", "--space object", Input::Rules,
         layerChosen(nm::test::kBehindFar, nm::test::kNear)},
        {"hit_front_furthest", "--space object --hit front-furthest", "--space object", Input::Rules,
         layerChosen(nm::test::kFar, nm::test::kNear)},
        {"hit_normal", "--space object --hit normal", "--space object", Input::Rules,
         layerChosen(nm::test::kBehindFlat, nm::test::kNear)},
        {"tie_front", "--space object --tie front", "--space object", Input::Ties,
         layerChosen(nm::test::kTieFront, nm::test::kTieBehind)},
        {"tie_normal", "--space object --tie normal", "--space object --tie front", Input::Ties,
         layerChosen(nm::test::kTieBehind, nm::test::kTieFront)},
        {"max_distance", "--space object --max-distance 0.2", "--space object", Input::Distance,
         [](const Bake& w, const Bake& b) {
             EXPECT_EQ(jsonNumber(w.json, "misses"), jsonNumber(w.json, "samples")) << w.json;
             EXPECT_LT(worstAngle(w.image, {0, 0, 1}), 0.5) << "misses keep the low-poly normal";
             EXPECT_EQ(jsonNumber(b.json, "misses"), 0) << b.json;
             EXPECT_LT(worstAngle(b.image, kAbove.normal), 1.0);
         }},
        // Any thread count: the same bytes (occlusion too, whose rays are hashed from the texel).
        {"threads", "--threads 1 --occlusion 16", "--threads 2 --occlusion 16", Input::Ring,
         [](const Bake& w, const Bake& b) {
             EXPECT_GT(jsonNumber(w.json, "occlusion_rays"), 0) << w.json;
             EXPECT_EQ(nm::test::readBytes(w.output), nm::test::readBytes(b.output));
         }},
        {"width_height", "--space object --width 48 --height 16", "--space object --size 16", Input::Sines, mapSize(48, 16)},
        {"width_alone", "--space object --width 24", "--space object --size 16", Input::Sines, mapSize(24, 24)},
        // A looser occlusion target takes fewer rays; the written alpha (16 bits) is k / the rays chosen,
        // and differs from the tighter bake by less than the looser target. No dilation: gutter texels
        // would be means of their neighbours, off the grid.
        {"target_occlusion_error",
         "--size 64 --dilate 0 --target-error 5 --calibration-points 512 --occlusion auto --16bit --target-occlusion-error 0.05",
         "--size 64 --dilate 0 --target-error 5 --calibration-points 512 --occlusion auto --16bit --target-occlusion-error 0.005",
         Input::Ring,
         [](const Bake& w, const Bake& b) {
             const long long loose = calibratedRays(w.json), tight = calibratedRays(b.json);
             ASSERT_GT(loose, 0) << w.json;
             std::printf("  occlusion RMSE 0.05 -> %lld rays, 0.005 -> %lld rays, alpha RMS between them %.4f\n", loose,
                         tight, alphaRms(w.image, b.image));
             EXPECT_LT(loose, tight);
             ASSERT_EQ(w.image.channels, 4);
             EXPECT_EQ(shareOnRayGrid(w.image, static_cast<int>(loose)), 1.0) << loose << " rays";
             EXPECT_EQ(shareOnRayGrid(b.image, static_cast<int>(tight)), 1.0) << tight << " rays";
             EXPECT_LT(alphaRms(w.image, b.image), 0.05);
             EXPECT_GT(alphaRms(w.image, b.image), 0.0);
         }},
    };
    return cases;
}

class BakeOption : public ::testing::TestWithParam<OptionCase> {};

TEST_P(BakeOption, ChangesTheMapAsItSays) {
    const OptionCase& c = GetParam();
    const auto dir = nm::test::scratchDir();
    const Inputs in = writeInputs(c.input, dir);
    // Small maps unless the case sets its own size.
    const auto sized = [](const std::string& o) {
        return o.find("--size") == std::string::npos && o.find("--width") == std::string::npos ? o + " --size 32" : o;
    };
    const Bake with = runBake(in, sized(c.options), dir, "with");
    ASSERT_EQ(with.run.status, 0) << with.run.output();
    const Bake base = runBake(in, sized(c.baseOptions), dir, "base");
    ASSERT_EQ(base.run.status, 0) << base.run.output();
    ASSERT_FALSE(with.image.empty());
    c.check(with, base);
}

INSTANTIATE_TEST_SUITE_P(Cli, BakeOption, ::testing::ValuesIn(optionCases()),
                         [](const ::testing::TestParamInfo<OptionCase>& info) { return std::string(info.param.name); });

// nmkit pipeline with --occlusion auto (the README's --target-error command, triangles and size fixed to
// keep it small): the fewest candidate rays under --target-occlusion-error (default 0.02) are chosen,
// baked and referenced by the asset; a tighter target chooses more.
TEST(PipelineOcclusionAuto, ChoosesTheFewestRaysUnderTheTarget) {
    const auto dir = nm::test::scratchDir();
    ASSERT_EQ(nm::test::runNmkit("generate embossed-ring --around 96 --tube 32 -o " + quote(dir / "high.ply"), dir).status, 0);
    struct Run {
        std::string target;  // empty: the default
        long long rays = 0;
        nm::Image occlusion;
    };
    std::vector<Run> runs(2);
    runs[1].target = "0.005";
    for (Run& r : runs) {
        const std::string name = r.target.empty() ? "default" : "tight";
        const auto run = nm::test::runNmkit(
            "pipeline " + quote(dir / "high.ply") + " -o " + quote(dir / (name + ".gltf")) +
                " --triangles 1000 --size 64 --calibration-points 512 --target-error 5 --occlusion auto --bent --json" +
                (r.target.empty() ? "" : " --target-occlusion-error " + r.target),
            dir);
        ASSERT_EQ(run.status, 0) << run.output();
        const std::string& json = run.stdoutText;
        const nlohmann::json parsed = nlohmann::json::parse(json);
        ASSERT_TRUE(parsed.contains("calibration") && parsed["calibration"].contains("ray_candidates")) << json;
        r.rays = calibratedRays(json);
        const double target = r.target.empty() ? 0.02 : std::atof(r.target.c_str());
        // The candidates were tried from the fewest rays up: every one before the chosen is over the target.
        std::vector<std::pair<long long, double>> tried;
        for (const nlohmann::json& candidate : parsed["calibration"]["ray_candidates"])
            tried.emplace_back(candidate["rays"].get<long long>(), candidate["occlusion_rmse"].get<double>());
        ASSERT_FALSE(tried.empty()) << json;
        EXPECT_EQ(tried.back().first, r.rays) << json;
        EXPECT_LT(tried.back().second, target) << json;
        for (std::size_t i = 0; i + 1 < tried.size(); ++i) EXPECT_GE(tried[i].second, target) << json;
        // The asset carries the occlusion map; the bent normals sit beside it.
        nm::GltfMaterialMaps maps;
        nm::readGltf(dir / (name + ".gltf"), &maps);
        EXPECT_EQ(maps.occlusionTexture, name + "_occlusion.png");
        EXPECT_TRUE(std::filesystem::exists(dir / (name + "_bent.png")));
        r.occlusion = nm::readImage(dir / (name + "_occlusion.png"));
    }
    std::printf("  pipeline --occlusion auto: default 0.02 -> %lld rays, 0.005 -> %lld rays\n", runs[0].rays, runs[1].rays);
    EXPECT_GT(runs[1].rays, runs[0].rays);
    // Different ray counts, different maps (both grey: R = G = B).
    EXPECT_NE(runs[0].occlusion.pixels, runs[1].occlusion.pixels);
}

// The smallest maps with occlusion on a real scan: exit 0, the size asked for, finite unit normals and
// occlusion in [0, 1] (EXR, so nothing is clamped by 8 bits).
TEST(BakeEdgeSizes, OneAndTwoTexelsWithOcclusionOnTheBunny) {
    NMKIT_REQUIRE_SHARED("models/stanford-bunny.obj");
    const auto dir = nm::test::scratchDir();
    for (int size : {1, 2}) {
        SCOPED_TRACE(fmt::format("--size {}", size));
        const auto normals = dir / fmt::format("n{}.exr", size), occlusion = dir / fmt::format("ao{}.exr", size);
        const auto run = nm::test::runNmkit(
            fmt::format("bake {} {} --size {} --occlusion 69 --occlusion-out {} -o {}",
                        quote(nm::test::sharedData("models/bunny-low-4800.obj")),
                        quote(nm::test::sharedData("models/stanford-bunny.obj")), size, quote(occlusion), quote(normals)),
            dir);
        ASSERT_EQ(run.status, 0) << run.output();
        const nm::Image n = nm::readImage(normals), ao = nm::readImage(occlusion);
        ASSERT_EQ(n.width, size);
        ASSERT_EQ(n.height, size);
        ASSERT_EQ(ao.width, size);
        for (int y = 0; y < size; ++y)
            for (int x = 0; x < size; ++x) {
                const glm::vec3 v = decoded(n, x, y);
                EXPECT_TRUE(std::isfinite(v.x) && std::isfinite(v.y) && std::isfinite(v.z));
                EXPECT_NEAR(glm::length(v), 1.0f, 1e-3f) << x << "," << y;
                const float a = ao.at(x, y)[0];
                EXPECT_TRUE(std::isfinite(a));
                EXPECT_GE(a, 0.0f);
                EXPECT_LE(a, 1.0f);
            }
    }
}

}  // namespace
