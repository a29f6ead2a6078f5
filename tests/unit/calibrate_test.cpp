// --target-error's calibration on an analytic heightfield whose texels span a good part of a wavelength,
// so supersampling matters: the truth of a texel is the normalised mean of the exact normal over its
// footprint (what supersampling converges to).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "bake/baker.h"
#include "bake/calibrate.h"
#include "bake_meshes.h"
#include "core/error.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "support/test_data.h"

namespace {

constexpr double kTau = 6.283185307179586;

float height(float x, float y) { return 0.01f * std::sin(float(kTau) * 7.0f * x) + 0.008f * std::sin(float(kTau) * 5.0f * y); }

glm::dvec3 exactNormal(double x, double y) {
    const double hx = 0.01 * kTau * 7.0 * std::cos(kTau * 7.0 * x), hy = 0.008 * kTau * 5.0 * std::cos(kTau * 5.0 * y);
    return glm::normalize(glm::dvec3(-hx, -hy, 1.0));
}

struct Field {
    nm::Mesh low = nm::test::flatPlane(0, 0, 1, 1, 0.0f, 2);
    nm::Mesh high = nm::test::gridMesh(
        240, 240, 0, 0, 1, 1, height, [](float x, float y) { return glm::vec3(exactNormal(x, y)); });
};

const Field& field() {
    static const Field f;
    return f;
}

nm::bake::Settings settingsFor(int size) {
    nm::bake::Settings s;
    s.width = s.height = size;
    s.space = nm::bake::Space::Object;
    return s;
}

// Mean angle of a bake against the footprint-averaged exact normal (16 x 16 quadrature per texel).
double meanErrorAgainstTruth(int size, int samples) {
    nm::bake::Settings s = settingsFor(size);
    s.samples = samples;
    const nm::bake::Maps maps = nm::bake::bake(field().low, field().high, s);
    double sum = 0.0;
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            glm::dvec3 mean(0.0);
            for (int j = 0; j < 16; ++j)
                for (int i = 0; i < 16; ++i)
                    mean += exactNormal((x + (i + 0.5) / 16.0) / size, 1.0 - (y + (j + 0.5) / 16.0) / size);
            const float* p = maps.normals.at(x, y);
            const double c = glm::dot(glm::normalize(mean), glm::normalize(glm::dvec3(p[0], p[1], p[2])));
            sum += std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / 3.141592653589793;
        }
    return sum / (size * size);
}

TEST(Calibrate, TighterTargetNeverPicksFewerSamples) {
    nm::bake::CalibrationOptions options;
    options.calibrationSize = 32;
    int previous = 0;
    for (double target : {5.0, 1.0, 0.5, 0.25, 0.1, 0.05, 0.02}) {
        options.targetDegrees = target;
        const nm::bake::Calibration c = nm::bake::calibrateSamples(field().low, field().high, settingsFor(48), options);
        std::printf("  target %.2f deg -> %d samples%s\n", target, c.chosenSamples, c.reached ? "" : " (not reached)");
        EXPECT_GE(c.chosenSamples, previous) << c.explanation;
        // Errors fall along the candidates that were tried before the choice.
        for (std::size_t i = 0; i + 1 < c.points.size(); ++i) EXPECT_GE(c.points[i].meanDegrees, target) << c.explanation;
        previous = c.chosenSamples;
    }
    EXPECT_GT(previous, 1);  // the tightest target needs supersampling on this field
}

TEST(Calibrate, ChosenConfigurationMeetsTargetAgainstAnalyticTruth) {
    const int size = 48;
    const double singleSampleError = meanErrorAgainstTruth(size, 1);
    const double target = 0.25 * singleSampleError;  // needs supersampling, reachable with 37
    nm::bake::CalibrationOptions options;
    options.targetDegrees = target;
    options.calibrationSize = 32;
    const nm::bake::Calibration c = nm::bake::calibrateSamples(field().low, field().high, settingsFor(size), options);
    std::fputs(c.explanation.c_str(), stdout);
    ASSERT_TRUE(c.reached);
    EXPECT_GT(c.chosenSamples, 1);
    const double measured = meanErrorAgainstTruth(size, c.chosenSamples);
    std::printf("  1 sample: %.3f deg; target %.3f deg; chosen %d samples: %.3f deg against the truth\n", singleSampleError,
                target, c.chosenSamples, measured);
    EXPECT_LT(measured, target);
}

TEST(Calibrate, RejectsNonPositiveTarget) {
    nm::bake::CalibrationOptions options;
    options.targetDegrees = 0.0;
    EXPECT_THROW(nm::bake::calibrateSamples(field().low, field().high, settingsFor(32), options), nm::Error);
}

// nmkit bake --target-error: prints the calibration and bakes with the chosen sample count.
TEST(Calibrate, BakeCommandReportsItsChoice) {
    const auto dir = nm::test::scratchDir();
    nm::writeMesh(dir / "low.obj", field().low);
    nm::writeMesh(dir / "high.obj", field().high);
    const std::string command = std::string(NMKIT_BIN_DIR) + "/nmkit bake " + (dir / "low.obj").string() + " " +
                                (dir / "high.obj").string() + " --space object --size 48 --target-error 0.1 -o " +
                                (dir / "n.png").string() + " 2>" + (dir / "stderr.txt").string();
    ASSERT_EQ(std::system(command.c_str()), 0);
    std::stringstream text;
    text << std::ifstream(dir / "stderr.txt").rdbuf();
    // The calibration map is never larger than the map; 48^2 texels with 17 samples each were baked.
    EXPECT_NE(text.str().find("calibration: 48x48 texels with the footprint of a 48x48 map"), std::string::npos) << text.str();
    EXPECT_NE(text.str().find("chose 17 samples/texel"), std::string::npos) << text.str();
    EXPECT_NE(text.str().find(" 39168 hits"), std::string::npos) << text.str();
    EXPECT_EQ(nm::readImage(dir / "n.png").width, 48);
}

}  // namespace
