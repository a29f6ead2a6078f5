// normalmapper (ATI NormalMapper 3.2's command line), one case per flag: each runs the command with the
// flag and again without it (or with the flag it is the counterpart of), and checks the difference the
// flag promises, on ATI's AddedBump sample or on stacked planes whose answers are known in closed form.
// Outputs are PNG (the extension picks the format), which spares each run OpenImageIO's start-up.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "bake_meshes.h"
#include "layer_meshes.h"
#include "io/image.h"
#include "io/nmf.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

using nm::test::addQuad;
using nm::test::Layer;
using nm::test::layers;
using nm::test::lowPlane;
using nm::test::tilted;
using nm::test::kBehindFar, nm::test::kBehindFlat, nm::test::kBehindNear, nm::test::kFar, nm::test::kFront,
    nm::test::kNear, nm::test::kTieBehind, nm::test::kTieFront, nm::test::kWallHeight, nm::test::kWallX;

// Behind only: d/D fall back to the closest one, f takes the deeper.
const Layer kBehindDeep{-0.4f, tilted(25, 270)};
// Cutoffs: closest first, each tilted less than the one before; cosines -0.34, -0.09, 0.26, 0.64, 0.87
// against ATI's thresholds L -0.4, l -0.1, default 0.1, a 0.4, A 0.7.
const Layer kTilt110{0.05f, tilted(110, 0)}, kTilt95{0.1f, tilted(95, 90)}, kTilt75{0.125f, tilted(75, 180)},
    kTilt50{0.15f, tilted(50, 270)}, kTilt30{0.2f, tilted(30, 45)};
// v: one layer 0.2 in front.
const Layer kAt02{0.2f, tilted(30, 0)};

// Samples: a map of 33 texels a side puts texel x at u = x / 32, its sub-samples at (x + offset) / 32. The
// high-poly is striped in x by where a sample lands within its texel (offset f = 32 u - x): band A
// |f| < 0.15 around the centre, band C |f| > 0.45 around the texel corners (where only k's samples go),
// band B between; so a texel's normal is the mean of A, B and C weighted by its samples in each.
constexpr int kStripedSize = 33;
const glm::vec3 kBandA = tilted(30, 0), kBandB = tilted(30, 180), kBandC = tilted(30, 90);
nm::Mesh stripes() {
    nm::Mesh m;
    const struct {
        float from, to;
        glm::vec3 normal;
    } bands[] = {{-0.5f, -0.45f, kBandC}, {-0.45f, -0.15f, kBandB}, {-0.15f, 0.15f, kBandA}, {0.15f, 0.45f, kBandB},
                 {0.45f, 0.5f, kBandC}};
    const float span = kStripedSize - 1;
    for (int texel = -16; texel <= 48; ++texel)
        for (const auto& b : bands) {
            const float x0 = (texel + b.from) / span, x1 = (texel + b.to) / span;
            addQuad(m, {x0, -0.5f, 0.1f}, {x1, -0.5f, 0.1f}, {x1, 1.5f, 0.1f}, {x0, 1.5f, 0.1f}, b.normal);
        }
    return m;
}
// One low-poly triangle around the whole uv square: no sub-sample is moved onto its texel's triangle.
nm::Mesh lowTriangle() {
    nm::Mesh m;
    for (const glm::vec3& p : {glm::vec3(-1, -1, 0), glm::vec3(4, -1, 0), glm::vec3(-1, 4, 0)}) {
        m.positions.push_back(p);
        m.normals.emplace_back(0, 0, 1);
        m.uvs.emplace_back(p.x, p.y);
    }
    m.indices = {0, 1, 2};
    return m;
}

// Displacement: the plane z = 0.1 + 0.05 x, so d runs from 0.1 to 0.15 across the map.
nm::Mesh slope() {
    nm::Mesh m;
    const glm::vec3 n = glm::normalize(glm::vec3(-0.05f, 0.0f, 1.0f));
    auto z = [](float x) { return 0.1f + 0.05f * x; };
    addQuad(m, {-0.5f, -0.5f, z(-0.5f)}, {1.5f, -0.5f, z(1.5f)}, {1.5f, 1.5f, z(1.5f)}, {-0.5f, 1.5f, z(-0.5f)}, n);
    return m;
}

// The inputs a case runs on.
enum class Input { AddedBump, Stripes, Rules, Ties, Behind, BehindOnly, Cutoffs, Distance, Chart, Wall, Slope };

struct Inputs {
    std::string low, high;
};

Inputs writeInputs(Input input, const std::filesystem::path& dir) {
    if (input == Input::AddedBump) {
        return {nm::test::sharedData("ati/AddedBumpL.nmf").string(), nm::test::sharedData("ati/AddedBumpH.nmf").string()};
    }
    nm::Mesh low = lowPlane(), high;
    switch (input) {
        case Input::Stripes:
            low = lowTriangle();
            high = stripes();
            break;
        case Input::Rules: high = layers({kNear, kFar, kBehindFlat, kBehindFar}); break;
        case Input::Ties: high = layers({kTieFront, kTieBehind}); break;
        case Input::Behind: high = layers({kBehindNear, kFront}); break;
        case Input::BehindOnly: high = layers({kBehindNear, kBehindDeep}); break;
        case Input::Cutoffs: high = layers({kTilt110, kTilt95, kTilt75, kTilt50, kTilt30}); break;
        case Input::Distance: high = layers({kAt02}); break;
        case Input::Chart:
            // One chart in the middle of the map (uv 0.3 ... 0.7), the rest gutter for dilation to fill.
            low = lowPlane(0.3f, 0.7f);
            high = layers({{0.1f, {0, 0, 1}}});
            break;
        case Input::Wall: high = nm::test::floorAndWall(); break;
        case Input::Slope: high = slope(); break;
        case Input::AddedBump: break;
    }
    nm::writeNmf(dir / "low.nmf", low);
    nm::writeNmf(dir / "high.nmf", high);
    return {(dir / "low.nmf").string(), (dir / "high.nmf").string()};
}

// One normalmapper run and what it wrote.
struct Bake {
    nm::test::CliResult run;
    std::filesystem::path output;  // the map (NAME.png: h, H and i write a 16-bit PNG of the same name)
    nm::Image image;
    long long texels = 0, samples = 0, hits = 0, misses = 0;  // from the "Wrote" line
};

Bake runNormalMapper(const Inputs& in, const std::string& flags, int width, int height, const std::string& value,
                     const std::filesystem::path& dir, const std::string& name) {
    Bake b;
    b.output = dir / (name + ".png");
    const std::string args = (flags.empty() ? "" : "-" + flags + " ") + nm::test::quote(in.low) + " " +
                             nm::test::quote(in.high) + fmt::format(" {} {} ", width, height) +
                             (value.empty() ? "" : value + " ") + nm::test::quote(b.output);
    b.run = nm::test::runProgram("normalmapper", args, dir);
    if (b.run.status != 0 || !std::filesystem::exists(b.output)) return b;
    b.image = nm::readImage(b.output);
    const std::size_t at = b.run.stdoutText.find(fmt::format(": {}x{}, ", width, height));
    if (at != std::string::npos)
        std::sscanf(b.run.stdoutText.c_str() + at, ": %*dx%*d, %lld texels, %lld samples, %lld hits, %lld misses", &b.texels,
                    &b.samples, &b.hits, &b.misses);
    return b;
}

using nm::test::decoded;
using nm::test::worstAngle;

// Texels that hold a baked or dilated normal: the chart's normal is +Z (blue 1), the background the
// zero vector (0.5).
struct Filled {
    int count = 0, x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
    int width() const { return x1 - x0 + 1; }
    int height() const { return y1 - y0 + 1; }
};
Filled filledTexels(const nm::Image& image) {
    Filled f;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x)
            if (image.at(x, y)[2] > 0.75f) {
                ++f.count;
                f.x0 = std::min(f.x0, x), f.y0 = std::min(f.y0, y), f.x1 = std::max(f.x1, x), f.y1 = std::max(f.y1, y);
            }
    return f;
}

// The share of texels with 0 < alpha < 1 whose alpha is k / rays for a whole k, within half a 16-bit step
// (and float rounding: k / rays a hair under a half step rounds up): occlusion is the fraction of `rays`
// hemisphere rays that escape.
double shareOnRayGrid(const nm::Image& image, int rays) {
    int partial = 0, onGrid = 0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const double a = image.at(x, y)[3];
            if (a <= 0.0 || a >= 1.0) continue;
            ++partial;
            const double k = a * rays;
            if (std::abs(k - std::round(k)) <= rays * 0.51 / 65535.0) ++onGrid;
        }
    return partial ? static_cast<double>(onGrid) / partial : 0.0;
}

// RMS of alpha against the infinite-wall closed form; texel x sits at u = x / (W - 1) (ATI).
double wallRms(const nm::Image& image) {
    double sum = 0.0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const double u = static_cast<double>(x) / (image.width - 1);
            const double e = image.at(x, y)[3] - nm::test::wallOcclusion(kWallX - u, kWallHeight);
            sum += e * e;
        }
    return std::sqrt(sum / (image.width * image.height));
}

int pngBitDepth(const std::filesystem::path& path) {
    const std::vector<char> bytes = nm::test::readBytes(path);
    return bytes.size() > 24 ? static_cast<unsigned char>(bytes[24]) : 0;  // IHDR's bit depth
}

// How a flag's run and the run it is compared with (`base`) must differ.
using Check = std::function<void(const Bake& with, const Bake& base)>;

struct FlagCase {
    const char* name;  // the test's name: the flag, then what is shown
    std::string flags;
    std::string baseFlags;  // the run it is compared with (usually none: the default)
    Input input;
    int size;
    std::string value;  // v's distance (the base run has no v)
    Check check;
};

// What gtest prints for a case.
void PrintTo(const FlagCase& c, std::ostream* os) { *os << "-" << c.flags << " against -" << c.baseFlags; }

// Every texel from the layer whose normal is `with`, where the default took `base`'s.
Check layerChosen(Layer with, Layer base) {
    return [=](const Bake& w, const Bake& b) {
        EXPECT_LT(worstAngle(w.image, with.normal), 1.0) << "every texel from the layer at z = " << with.z;
        EXPECT_LT(worstAngle(b.image, base.normal), 1.0) << "without the flag, the layer at z = " << base.z;
    };
}

// ATI's pattern: the centre, with k the 4 corners, and for a digit an n x n grid at (i + 1) / (n + 1) - 0.5.
// Every texel must show the mean of the bands its samples land in, and the default (the centre) band A.
Check samplePattern(int grid, bool corners) {
    return [=](const Bake& w, const Bake& b) {
        float weightA = 1.0f, weightB = 0.0f, weightC = corners ? 4.0f : 0.0f;
        for (int i = 0; i < grid; ++i) {
            const float offset = static_cast<float>(i + 1) / (grid + 1) - 0.5f;
            (std::abs(offset) < 0.15f ? weightA : weightB) += static_cast<float>(grid);  // a column of the grid
        }
        const glm::vec3 expected = weightA * kBandA + weightB * kBandB + weightC * kBandC;
        ASSERT_GT(w.texels, 0) << w.run.stdoutText;
        EXPECT_EQ(w.samples, w.texels * (1 + (corners ? 4 : 0) + grid * grid)) << w.run.stdoutText;
        EXPECT_LT(worstAngle(w.image, expected), 0.5)
            << "every texel the mean of " << weightA << " A, " << weightB << " B and " << weightC << " C samples";
        EXPECT_EQ(b.samples, b.texels) << "one sample a texel without it";
        EXPECT_LT(worstAngle(b.image, kBandA), 0.5) << "the centre alone: band A";
    };
}

// A chart of 52 x 52 touched texels (uv 0.3..0.7 at u * 127: 38.1 ... 88.9, texels 38 ... 89) grown by
// `rings` texels of gutter on every side, filled solid; the default fills 10.
Check gutter(int rings) {
    return [=](const Bake& w, const Bake& b) {
        const Filled f = filledTexels(w.image), d = filledTexels(b.image);
        EXPECT_EQ(f.width(), 52 + 2 * rings);
        EXPECT_EQ(f.height(), 52 + 2 * rings);
        EXPECT_EQ(f.count, f.width() * f.height()) << "dilation fills the gutter solid";
        EXPECT_EQ(d.width(), 52 + 2 * 10) << "the default fills 10 texels";
    };
}

Check occlusionRays(int rays, double rmsTolerance) {
    return [=](const Bake& w, const Bake& b) {
        ASSERT_EQ(w.image.channels, 4) << "occlusion goes into alpha";
        EXPECT_EQ(b.image.channels, 3) << "no alpha without it";
        EXPECT_EQ(pngBitDepth(w.output), 16);
        EXPECT_LT(wallRms(w.image), rmsTolerance) << "against 1/2 + d / (2 sqrt(d^2 + h^2))";
        EXPECT_EQ(shareOnRayGrid(w.image, rays), 1.0) << "every value is k / " << rays;
        for (int other : {69, 149, 261, 581}) {
            if (other != rays) {
                EXPECT_LT(shareOnRayGrid(w.image, other), 0.5) << "not k / " << other;
            }
        }
    };
}

// Bent normals lean away from the wall (-X), more near it; the plain normals are +Z everywhere.
Check bentNormals(int rays) {
    return [=](const Bake& w, const Bake& b) {
        ASSERT_EQ(w.image.channels, 4);
        EXPECT_LT(worstAngle(b.image, {0, 0, 1}), 0.5) << "the floor's normal without it";
        const int n = w.image.width;
        double nearWall = 0.0, farFromWall = 0.0;
        for (int y = 0; y < n; ++y) {
            nearWall += decoded(w.image, n - 1, y).x / n;
            farFromWall += decoded(w.image, 0, y).x / n;
        }
        EXPECT_LT(nearWall, -0.1) << "leans away from the wall";
        EXPECT_LT(nearWall, farFromWall - 0.05) << "more near it";
        EXPECT_EQ(shareOnRayGrid(w.image, rays), 1.0) << "occlusion alongside from " << rays << " rays";
    };
}

// A 16-bit PNG of the same bake as the 8-bit default.
Check sixteenBit() {
    return [](const Bake& w, const Bake& b) {
        EXPECT_EQ(pngBitDepth(w.output), 16);
        EXPECT_EQ(pngBitDepth(b.output), 8);
        ASSERT_EQ(w.image.pixels.size(), b.image.pixels.size());
        std::size_t offGrid = 0;
        float worst = 0.0f;
        for (std::size_t i = 0; i < w.image.pixels.size(); ++i) {
            worst = std::max(worst, std::abs(w.image.pixels[i] - b.image.pixels[i]));
            const float steps = w.image.pixels[i] * 255.0f;
            if (std::abs(steps - std::round(steps)) > 0.01f) ++offGrid;
        }
        EXPECT_LE(worst, 0.5f / 255 + 1e-4f) << "the 8-bit map is this one rounded";
        EXPECT_GT(offGrid, w.image.pixels.size() / 2) << "finer than 8-bit steps";
    };
}

Check sameBytes() {
    return [](const Bake& w, const Bake& b) {
        EXPECT_EQ(nm::test::readBytes(w.output), nm::test::readBytes(b.output)) << "accepted and ignored";
    };
}

const std::vector<FlagCase>& flagCases() {
    static const std::vector<FlagCase> cases = [] {
        std::vector<FlagCase> c;
        // 1-9, 0: the centre plus an n x n grid, n = digit + 1 (0: 11); k adds the 4 corners.
        for (int d = 0; d <= 9; ++d) {
            const int grid = d == 0 ? 11 : d + 1;
            c.push_back({"", std::to_string(d), "", Input::Stripes, kStripedSize, "", samplePattern(grid, false)});
        }
        c.push_back({"k_corners", "k", "", Input::Stripes, kStripedSize, "", samplePattern(0, true)});
        c.push_back({"k_with_grid", "2k", "", Input::Stripes, kStripedSize, "", samplePattern(3, true)});
        // Dilation.
        c.push_back({"e_no_gutter", "e", "", Input::Chart, 128, "", gutter(0)});
        c.push_back({"E_15_texels", "E", "", Input::Chart, 128, "", gutter(15)});
        c.push_back({"g_20_texels", "g", "", Input::Chart, 128, "", gutter(20)});
        c.push_back({"G_30_texels", "G", "", Input::Chart, 128, "", gutter(30)});
        // z: only texels whose centre is inside (39 ... 88: 50 a side) instead of every texel touched (52).
        c.push_back({"z_no_edge_copy", "ez", "e", Input::Chart, 128, "", [](const Bake& w, const Bake& b) {
                         const Filled f = filledTexels(w.image), d = filledTexels(b.image);
                         EXPECT_EQ(f.width(), 50);
                         EXPECT_EQ(f.height(), 50);
                         EXPECT_EQ(d.width(), 52);
                         EXPECT_EQ(f.x0, d.x0 + 1) << "one ring of edge texels fewer";
                     }});
        // B: a 3x3 box filter of the vectors, renormalised.
        c.push_back({"B_box_filter", "B", "", Input::AddedBump, 64, "", [](const Bake& w, const Bake& b) {
                         const int n = b.image.width;
                         double toFiltered = 0.0, baseToFiltered = 0.0;
                         for (int y = 0; y < n; ++y)
                             for (int x = 0; x < n; ++x) {
                                 glm::vec3 sum(0.0f);
                                 for (int dy = -1; dy <= 1; ++dy)
                                     for (int dx = -1; dx <= 1; ++dx)
                                         sum += decoded(b.image, std::clamp(x + dx, 0, n - 1), std::clamp(y + dy, 0, n - 1));
                                 toFiltered += nm::test::angleDegrees(decoded(w.image, x, y), sum) / (n * n);
                                 baseToFiltered += nm::test::angleDegrees(decoded(b.image, x, y), sum) / (n * n);
                             }
                         std::printf("  B: mean %.3f deg from the box-filtered default (the default itself %.3f)\n",
                                     toFiltered, baseToFiltered);
                         EXPECT_LT(toFiltered, 0.5);
                         EXPECT_GT(baseToFiltered, 4.0 * toFiltered);
                     }});
        // Hit rules.
        c.push_back({"c_tie_goes_in_front", "c", "", Input::Ties, 32, "", layerChosen(kTieFront, kTieBehind)});
        c.push_back({"C_tie_by_normal", "C", "c", Input::Ties, 32, "", layerChosen(kTieBehind, kTieFront)});
        c.push_back({"f_furthest", "f", "", Input::Rules, 32, "", layerChosen(kBehindFar, kNear)});
        c.push_back({"F_furthest_tie_by_normal", "F", "f", Input::Ties, 32, "", layerChosen(kTieBehind, kTieFront)});
        c.push_back({"d_furthest_in_front", "d", "", Input::Rules, 32, "", layerChosen(kFar, kNear)});
        c.push_back({"D_else_closest_behind", "D", "f", Input::BehindOnly, 32, "", layerChosen(kBehindNear, kBehindDeep)});
        c.push_back({"b_normal_closest", "b", "", Input::Rules, 32, "", layerChosen(kBehindFlat, kNear)});
        c.push_back({"X_front_only", "X", "", Input::Behind, 32, "", layerChosen(kFront, kBehindNear)});
        // v: the distance limit (the layer is 0.2 away).
        c.push_back({"v_below_the_layer", "v", "", Input::Distance, 32, "0.1", [](const Bake& w, const Bake& b) {
                         EXPECT_EQ(w.misses, w.texels) << w.run.stdoutText;
                         EXPECT_LT(worstAngle(w.image, {0, 0, 1}), 0.5) << "misses keep the low-poly normal";
                         EXPECT_EQ(b.hits, b.texels);
                         EXPECT_LT(worstAngle(b.image, kAt02.normal), 1.0);
                     }});
        c.push_back({"v_past_the_layer", "v", "", Input::Distance, 32, "0.3", sameBytes()});
        // Cutoff cosines: the closest layer that passes.
        c.push_back({"a_cutoff_0_4", "a", "", Input::Cutoffs, 32, "", layerChosen(kTilt50, kTilt75)});
        c.push_back({"A_cutoff_0_7", "A", "", Input::Cutoffs, 32, "", layerChosen(kTilt30, kTilt75)});
        c.push_back({"l_cutoff_minus_0_1", "l", "", Input::Cutoffs, 32, "", layerChosen(kTilt95, kTilt75)});
        c.push_back({"L_cutoff_minus_0_4", "L", "", Input::Cutoffs, 32, "", layerChosen(kTilt110, kTilt75)});
        // Occlusion rays into alpha; h keeps 16 bits, so each value shows its ray count.
        c.push_back({"r_69_rays", "hr", "h", Input::Wall, 32, "", occlusionRays(69, 0.05)});
        c.push_back({"R_149_rays", "hR", "h", Input::Wall, 32, "", occlusionRays(149, 0.03)});
        c.push_back({"o_261_rays", "ho", "h", Input::Wall, 32, "", occlusionRays(261, 0.03)});
        c.push_back({"O_581_rays", "hO", "h", Input::Wall, 32, "", occlusionRays(581, 0.02)});
        c.push_back({"o_8bit_alpha", "o", "", Input::Wall, 32, "", [](const Bake& w, const Bake& b) {
                         ASSERT_EQ(w.image.channels, 4);
                         EXPECT_EQ(b.image.channels, 3);
                         EXPECT_LT(wallRms(w.image), 0.03);
                     }});
        // Bent normals instead of normals (with o alongside to show the ray count).
        c.push_back({"n_bent_261_rays", "hon", "ho", Input::Wall, 32, "", bentNormals(261)});
        c.push_back({"N_bent_581_rays", "hoN", "ho", Input::Wall, 32, "", bentNormals(581)});
        // y: disp-NAME.png, 16 bits, 0.5 + d / (2 max|d|) with d = 0.1 + 0.05 u.
        c.push_back({"y_displacement", "y", "", Input::Slope, 32, "", [](const Bake& w, const Bake& b) {
                         const auto disp = w.output.parent_path() / ("disp-" + w.output.stem().string() + ".png");
                         const auto none = b.output.parent_path() / ("disp-" + b.output.stem().string() + ".png");
                         EXPECT_FALSE(std::filesystem::exists(none));
                         ASSERT_TRUE(std::filesystem::exists(disp)) << w.run.output();
                         EXPECT_EQ(pngBitDepth(disp), 16);
                         EXPECT_NE(w.run.stdoutText.find("maximum displacement 0.15"), std::string::npos) << w.run.stdoutText;
                         const nm::Image d = nm::readImage(disp);
                         double worst = 0.0;
                         for (int y = 0; y < d.height; ++y)
                             for (int x = 0; x < d.width; ++x) {
                                 const double u = static_cast<double>(x) / (d.width - 1);
                                 worst = std::max(worst, std::abs(d.at(x, y)[0] - (0.5 + (0.1 + 0.05 * u) / 0.3)));
                             }
                         EXPECT_LT(worst, 2e-4);
                     }});
        // 16-bit outputs.
        for (const char* f : {"h", "H", "i"})
            c.push_back({"", f, "", Input::AddedBump, 32, "", sixteenBit()});
        // Accepted for compatibility: the same bytes.
        for (const char* f : {"t", "T", "p", "P"})
            c.push_back({"", f, "", Input::AddedBump, 32, "", sameBytes()});
        return c;
    }();
    return cases;
}

class NormalMapperFlag : public ::testing::TestWithParam<FlagCase> {};

TEST_P(NormalMapperFlag, ChangesTheMapAsItSays) {
    const FlagCase& c = GetParam();
    if (c.input == Input::AddedBump) NMKIT_REQUIRE_SHARED("ati/AddedBumpH.nmf");
    const auto dir = nm::test::scratchDir();
    const Inputs in = writeInputs(c.input, dir);
    const Bake with = runNormalMapper(in, "q" + c.flags, c.size, c.size, c.value, dir, "with");
    ASSERT_EQ(with.run.status, 0) << with.run.output();
    const Bake base = runNormalMapper(in, "q" + c.baseFlags, c.size, c.size, "", dir, "base");
    ASSERT_EQ(base.run.status, 0) << base.run.output();
    ASSERT_FALSE(with.image.empty());
    c.check(with, base);
}

std::string caseName(const ::testing::TestParamInfo<FlagCase>& info) {
    if (*info.param.name) return info.param.name;
    // Digits and single letters: gtest names must start alike, so "digit_3", "flag_t".
    const std::string& f = info.param.flags;
    return (std::isdigit(static_cast<unsigned char>(f[0])) ? "digit_" : "flag_") + f;
}

INSTANTIATE_TEST_SUITE_P(Ati, NormalMapperFlag, ::testing::ValuesIn(flagCases()), caseName);

// The smallest maps, with and without occlusion: exit 0, the size asked for, unit vectors, alpha in [0, 1].
TEST(NormalMapperEdgeSizes, TwoByOneAndTwoByTwoWithAndWithoutOcclusion) {
    NMKIT_REQUIRE_SHARED("ati/AddedBumpH.nmf");
    const auto dir = nm::test::scratchDir();
    const Inputs in = writeInputs(Input::AddedBump, dir);
    for (const auto& [w, h] : {std::pair{2, 1}, std::pair{2, 2}})
        for (const std::string flags : {"q", "qo"}) {
            SCOPED_TRACE(fmt::format("{}x{} -{}", w, h, flags));
            const Bake b = runNormalMapper(in, flags, w, h, "", dir, fmt::format("n{}x{}{}", w, h, flags));
            ASSERT_EQ(b.run.status, 0) << b.run.output();
            ASSERT_EQ(b.image.width, w);
            ASSERT_EQ(b.image.height, h);
            ASSERT_EQ(b.image.channels, flags == "qo" ? 4 : 3);
            EXPECT_EQ(b.misses, 0);
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const glm::vec3 n = decoded(b.image, x, y);
                    EXPECT_NEAR(glm::length(n), 1.0f, 0.02f) << x << "," << y;
                    EXPECT_GT(n.z, 0.5f) << "the bumps face out of the plane";
                    if (b.image.channels == 4) {
                        EXPECT_GE(b.image.at(x, y)[3], 0.0f);
                        EXPECT_LE(b.image.at(x, y)[3], 1.0f);
                    }
                }
        }
}

}  // namespace
