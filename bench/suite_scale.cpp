// Cost against high-poly size (bench/run.sh), one measurement per process so the peak resident set
// (getrusage ru_maxrss) belongs to that measurement alone. The high-poly is the analytic heightfield of
// suite_bake at cells x cells (2 cells^2 triangles).
//   --what bake:   a 512^2 object-space bake of the flat square from it (BVH build, raster, rays, dilation)
//   --what render: the heightfield lit per pixel (effects/per-pixel), 512x512 offscreen on llvmpipe
// Prints one CSV row: what,triangles,wall_s,cpu_s,peak_rss_mib (render: per frame, after a warm-up frame).
// Usage: suite_scale --what bake|render --triangles N [--header]
#include <cmath>

#include <fmt/format.h>

#include "bake/baker.h"
#include "gl/context.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "suite_common.h"

int main(int argc, char** argv) try {
    if (suite::hasFlag(argc, argv, "--header")) {
        std::printf("what,triangles,wall_s,cpu_s,peak_rss_mib\n");
        return 0;
    }
    const std::string what = suite::optionValue(argc, argv, "--what", "bake");
    const double wanted = std::stod(suite::optionValue(argc, argv, "--triangles", "10000"));
    const int cells = std::max(2, static_cast<int>(std::lround(std::sqrt(wanted / 2.0))));
    const nm::Mesh high = suite::heightfieldMesh(cells);
    double wall = 0, cpu = 0;
    if (what == "bake") {
        nm::bake::BakeOptions s;
        s.width = s.height = 512;
        s.space = nm::bake::Space::Object;
        const suite::Timer t;
        nm::bake::bake(suite::flatSquare(), high, s);
        wall = t.wall(), cpu = t.cpu();
    } else if (what == "render") {
        auto gl = nm::gl::createOffscreenContext(512, 512, 1);
        gl->makeCurrent();
        nm::render::Renderer r(*gl);
        r.setMesh(high);
        r.setEffect("per-pixel");
        const auto camera = nm::render::Camera::framing(high, 1.0f, 30.0f, 40.0f);
        r.render(camera, {});  // uploads the mesh, compiles the variant
        gl->present();
        const int frames = 5;
        const suite::Timer t;
        for (int i = 0; i < frames; ++i) {
            r.render(camera, {});
            gl->present();
        }
        wall = t.wall() / frames, cpu = t.cpu() / frames;
    } else {
        throw nm::Error("--what: expected bake or render, got '" + what + "'");
    }
    std::printf("%s,%zu,%.5f,%.5f,%.1f\n", what.c_str(), high.triangleCount(), wall, cpu, suite::peakRssMiB());
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "suite_scale: %s\n", e.what());
    return 1;
}
