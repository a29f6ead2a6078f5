// The ATI-compatible command line: parity with ATI's own output for its AddedBump sample, flags,
// and clean failures.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <vector>

#include <gtest/gtest.h>

#include "io/image.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

nm::test::CliResult runNormalMapper(const std::string& arguments, const std::filesystem::path& dir) {
    return nm::test::runProgram("normalmapper", arguments, dir);
}

std::string ati(const char* name) { return nm::test::sharedData(std::string("ati/") + name).string(); }

}  // namespace

// ATI truncates when it quantises and we round, which alone accounts for about 0.2 deg of the mean.
TEST(NormalMapper, AddedBumpMatchesAtiOutput) {
    NMKIT_REQUIRE_SHARED("ati/AddedBumpOutput.tga");
    const auto dir = nm::test::scratchDir();
    const auto out = dir / "out.tga";
    const std::string args = ati("AddedBumpL.nmf") + " " + ati("AddedBumpH.nmf") + " 1024 1024 " + ati("AddedBump.tga") +
                             " 1 " + out.string();
    const auto run = runNormalMapper(args, dir);
    ASSERT_EQ(run.status, 0) << run.output();
    const nm::Image ours = nm::readImage(out), reference = nm::readImage(ati("AddedBumpOutput.tga"));
    ASSERT_EQ(ours.width, reference.width);
    ASSERT_EQ(ours.height, reference.height);
    std::vector<double> errors;
    for (int y = 0; y < ours.height; ++y)
        for (int x = 0; x < ours.width; ++x) {
            const float *p = ours.at(x, y), *q = reference.at(x, y);
            double a[3], b[3], dot = 0, la = 0, lb = 0;
            for (int c = 0; c < 3; ++c) {
                a[c] = 2.0 * p[c] - 1.0;
                b[c] = 2.0 * q[c] - 1.0;
                dot += a[c] * b[c];
                la += a[c] * a[c];
                lb += b[c] * b[c];
            }
            errors.push_back(std::acos(std::clamp(dot / std::sqrt(la * lb), -1.0, 1.0)) * 57.29577951308232);
        }
    std::sort(errors.begin(), errors.end());
    double mean = 0;
    for (double e : errors) mean += e;
    mean /= static_cast<double>(errors.size());
    const double p99 = errors[errors.size() * 99 / 100];
    std::printf("  AddedBump vs ATI: mean %.3f deg, p99 %.3f deg\n", mean, p99);
    EXPECT_LE(mean, 1.0);
    EXPECT_LE(p99, 2.0);
}

TEST(NormalMapper, OcclusionGoesIntoAlphaAndWorldSpaceIsFlatUp) {
    NMKIT_REQUIRE_SHARED("ati/AddedBumpH.nmf");
    const auto dir = nm::test::scratchDir();
    // The low-res plane onto itself: every normal is +Y in world space and nothing occludes.
    const auto flat = dir / "flat.tga";
    const auto self = runNormalMapper("-wrq " + ati("AddedBumpL.nmf") + " " + ati("AddedBumpL.nmf") + " 64 64 " + flat.string(), dir);
    ASSERT_EQ(self.status, 0) << self.output();
    const nm::Image plane = nm::readImage(flat);
    ASSERT_EQ(plane.channels, 4);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            ASSERT_NEAR(plane.at(x, y)[1], 1.0f, 1e-6f) << x << "," << y;
            ASSERT_EQ(plane.at(x, y)[3], 1.0f) << x << "," << y;
        }
    // Onto the bumpy high-res plane: a bump's flanks see less sky than the flat ground around it.
    const auto bumps = dir / "bumps.tga";
    const auto run = runNormalMapper("-wrq " + ati("AddedBumpL.nmf") + " " + ati("AddedBumpH.nmf") + " 64 64 " + bumps.string(), dir);
    ASSERT_EQ(run.status, 0) << run.output();
    const nm::Image image = nm::readImage(bumps);
    ASSERT_EQ(image.channels, 4);
    double flankAlpha = 0, groundAlpha = 0;
    int flanks = 0, ground = 0;
    float minAlpha = 1;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const float* p = image.at(x, y);
            const float up = p[1] * 2 - 1;  // world-space normal's y
            minAlpha = std::min(minAlpha, p[3]);
            if (up < 0.95f) flankAlpha += p[3], ++flanks;
            else if (up > 0.999f) groundAlpha += p[3], ++ground;
        }
    ASSERT_GT(flanks, 0);
    ASSERT_GT(ground, 0);
    std::printf("  AddedBump occlusion: min %.3f, %d flank texels %.3f, %d ground texels %.3f\n", minAlpha, flanks,
                flankAlpha / flanks, ground, groundAlpha / ground);
    EXPECT_LT(minAlpha, 0.8f);
    EXPECT_LT(flankAlpha / flanks, groundAlpha / ground - 0.05);
}

TEST(NormalMapper, MipChainsGoDownToOnePixel) {
    NMKIT_REQUIRE_SHARED("ati/AddedBumpL.nmf");
    const auto dir = nm::test::scratchDir();
    const std::string meshes = ati("AddedBumpL.nmf") + " " + ati("AddedBumpH.nmf");
    for (const char* flags : {"-Mq", "-mq"}) {
        const auto run = runNormalMapper(std::string(flags) + " " + meshes + " 16 8 " + (dir / "n.tga").string(), dir);
        ASSERT_EQ(run.status, 0) << run.output();
        const nm::Image last = nm::readImage(dir / "n_mip4.tga");
        EXPECT_EQ(last.width, 1);
        EXPECT_EQ(last.height, 1);
        EXPECT_EQ(nm::readImage(dir / "n_mip1.tga").width, 8);
        // -M averages the whole map (nearly straight up); -m samples one point of the bumps.
        EXPECT_GT(last.at(0, 0)[2], std::string(flags) == "-Mq" ? 0.95f : 0.75f) << flags;
    }
}

TEST(NormalMapper, BadCommandLinesFailWithoutOutput) {
    NMKIT_REQUIRE_SHARED("ati/AddedBumpL.nmf");
    const auto dir = nm::test::scratchDir();
    const auto out = dir / "o.tga";
    const std::string meshes = ati("AddedBumpL.nmf") + " " + ati("AddedBumpH.nmf");
    for (const std::string& args : {meshes + " 64 " + out.string(), "-v " + meshes + " 64 64 " + out.string(),
                                    "-j " + meshes + " 64 64 " + out.string(), meshes + " 64 sixty " + out.string(),
                                    ati("missing.nmf") + " " + ati("AddedBumpH.nmf") + " 64 64 " + out.string(),
                                    "-vq " + meshes + " 64 64 -3 " + out.string()}) {
        const auto run = runNormalMapper(args, dir);
        EXPECT_EQ(run.status, 1) << args;
        EXPECT_NE(run.stderrText.find("error:"), std::string::npos) << run.output();
        EXPECT_FALSE(std::filesystem::exists(out)) << args;
    }
}
