// Numerical stress for the render path (`nmkit render`: read, smooth normals, camera fit, OSMesa):
// the same sphere at scale 1e-6, 1e6 and a million units from the origin must be framed the same and
// lit, not lost off screen, clipped away or drawn black.
#include <cmath>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "io/image.h"
#include "io/obj.h"
#include "render/renderer.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kWidth = 96, kHeight = 72;

// A UV sphere without normals (the renderer computes smooth ones), built in double, rounded to float.
nm::Mesh sphere(double radius, const glm::dvec3& center, int around = 24, int rings = 12) {
    nm::Mesh m;
    for (int j = 0; j <= rings; ++j)
        for (int i = 0; i < around; ++i) {
            const double polar = kPi * j / rings, azimuth = 2.0 * kPi * i / around;
            m.positions.emplace_back(center + radius * glm::dvec3(std::sin(polar) * std::cos(azimuth), std::cos(polar),
                                                                  std::sin(polar) * std::sin(azimuth)));
        }
    const auto at = [around](int i, int j) { return static_cast<std::uint32_t>(j * around + i % around); };
    for (int j = 0; j < rings; ++j)
        for (int i = 0; i < around; ++i) {
            // Outward winding seen from outside (counter-clockwise).
            m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j), at(i + 1, j + 1)});
            m.indices.insert(m.indices.end(), {at(i, j), at(i + 1, j + 1), at(i, j + 1)});
        }
    return m;
}

struct Picture {
    nm::Image image;
    double coverage = 0;       // fraction of pixels that are not the background
    double meanCovered = 0;    // mean of the RGB values over those pixels
};

Picture renderThroughCli(const nm::Mesh& mesh, const std::string& name) {
    const auto dir = nm::test::scratchDir();
    const auto obj = dir / (name + ".obj"), png = dir / (name + ".png");
    nm::writeObj(obj, mesh);
    const auto run = nm::test::runNmkit(
        fmt::format("render {} --size {}x{} -o {}", nm::test::quote(obj), kWidth, kHeight, nm::test::quote(png)), dir);
    EXPECT_EQ(run.status, 0) << run.output();
    Picture p;
    if (!std::filesystem::exists(png)) return p;
    p.image = nm::readImage(png);
    const glm::vec3 bg = nm::render::Lighting{}.background;
    std::size_t covered = 0;
    for (int y = 0; y < p.image.height; ++y)
        for (int x = 0; x < p.image.width; ++x) {
            const float* c = p.image.at(x, y);
            if (std::abs(c[0] - bg.x) + std::abs(c[1] - bg.y) + std::abs(c[2] - bg.z) <= 0.02f) continue;
            ++covered;
            p.meanCovered += (c[0] + c[1] + c[2]) / 3.0;
        }
    p.coverage = static_cast<double>(covered) / (p.image.width * p.image.height);
    if (covered) p.meanCovered /= static_cast<double>(covered);
    return p;
}

// Fraction of pixels where some channel differs by more than 8/255.
double differingFraction(const nm::Image& a, const nm::Image& b) {
    if (a.width != b.width || a.height != b.height || a.channels != b.channels) return 1.0;
    std::size_t differing = 0;
    for (std::size_t i = 0; i < a.pixels.size(); i += a.channels)
        for (int c = 0; c < a.channels; ++c)
            if (std::abs(a.pixels[i + c] - b.pixels[i + c]) > 8.0f / 255.0f) {
                ++differing;
                break;
            }
    return static_cast<double>(differing) / (a.width * a.height);
}

}  // namespace

TEST(StressRender, TinyHugeAndFarAwayMeshesAreFramedAndLit) {
    const Picture unit = renderThroughCli(sphere(1.0, {0, 0, 0}), "unit");
    ASSERT_GT(unit.coverage, 0.25) << "the sphere fills the frame";
    ASSERT_GT(unit.meanCovered, 0.3) << "and is lit";
    const struct {
        const char* name;
        double radius;
        glm::dvec3 center;
    } cases[] = {{"scaled-1e-6", 1e-6, {0, 0, 0}}, {"scaled-1e6", 1e6, {0, 0, 0}}, {"offset-1e6", 100.0, {1e6, -1e6, 1e6}}};
    for (const auto& c : cases) {
        const Picture p = renderThroughCli(sphere(c.radius, c.center), c.name);
        EXPECT_NEAR(p.coverage, unit.coverage, 0.02) << c.name << ": framed like the unit sphere";
        EXPECT_GT(p.meanCovered, 0.3) << c.name << ": lit, not black";
        // Float positions a million units out are 1/16 apart, 1/1600 of this radius: the same picture.
        EXPECT_LT(differingFraction(p.image, unit.image), 0.01) << c.name;
    }
    // A unit sphere a million units out: positions are 1/16 of the radius apart there, so the sphere
    // itself is lumpy (that is the input, not the renderer), but it must still fill the frame, lit.
    const Picture far = renderThroughCli(sphere(1.0, {1e6, 1e6, -1e6}), "far");
    EXPECT_NEAR(far.coverage, unit.coverage, 0.1 * unit.coverage);
    EXPECT_GT(far.meanCovered, 0.3);
}
