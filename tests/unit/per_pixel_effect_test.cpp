// effects/per-pixel (per-pixel lighting from the interpolated mesh normals, the render benchmark's
// reference): on a coarse sphere it must shade closer to a dense sphere than per-vertex lighting does,
// and on the dense sphere both must nearly agree (per-vertex lighting converges to per-pixel).
#include <cmath>

#include <gtest/gtest.h>

#include "bake_meshes.h"
#include "gl/context.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "support/shared.h"

namespace {

constexpr int kSize = 160;

nm::Image draw(const nm::Mesh& mesh, const char* effect) {
    nm::render::Renderer renderer(nm::test::offscreenContext(kSize, kSize, 1));
    renderer.setMesh(mesh);
    renderer.setEffect(effect);
    // The same camera for every mesh: framed on the unit sphere.
    const auto camera = nm::render::Camera::framingSphere(glm::vec3(0.0f), 1.0f, 1.0f, 30.0f, 20.0f);
    return renderer.renderImage(camera, {});
}

// Mean absolute RGB difference over the pixels both images cover (the background is left out).
double meanDifference(const nm::Image& a, const nm::Image& b) {
    const glm::vec3 bg = nm::render::Lighting{}.background;
    double sum = 0.0;
    std::size_t n = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            const float *p = a.at(x, y), *q = b.at(x, y);
            auto isBackground = [&](const float* c) {
                return std::abs(c[0] - bg.x) + std::abs(c[1] - bg.y) + std::abs(c[2] - bg.z) < 1e-3f;
            };
            if (isBackground(p) || isBackground(q)) continue;
            for (int c = 0; c < 3; ++c) sum += std::abs(double(p[c]) - q[c]);
            n += 3;
        }
    EXPECT_GT(n, std::size_t(3 * kSize * kSize * 2 / 5));  // the sphere fills much of the view
    return sum / double(n);
}

TEST(PerPixelEffect, PerPixelLightingConvergesFasterThanPerVertex) {
    const nm::Mesh dense = nm::test::closedSphere(48, 1.0f, false);
    const nm::Image reference = draw(dense, "per-pixel");
    for (int subdivisions : {3, 6, 10}) {
        const nm::Mesh coarse = nm::test::closedSphere(subdivisions, 1.0f, false);
        const double perPixelCoarse = meanDifference(draw(coarse, "per-pixel"), reference);
        const double gouraudCoarse = meanDifference(draw(coarse, "gouraud"), reference);
        std::printf("  %2d subdivisions: mean |difference| to the dense per-pixel sphere: per-pixel %.4f, gouraud %.4f\n",
                    subdivisions, perPixelCoarse, gouraudCoarse);
        EXPECT_LT(perPixelCoarse, 0.75 * gouraudCoarse);  // measured 0.52-0.64: silhouettes and facets are common to both
    }
    const double gouraudDense = meanDifference(draw(dense, "gouraud"), reference);
    std::printf("  dense gouraud %.5f\n", gouraudDense);
    EXPECT_LT(gouraudDense, 2.0 / 255.0);
}

}  // namespace
