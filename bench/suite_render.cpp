// Render run time against image error (bench/run.sh): the Stanford bunny (69k triangles) simplified to
// LODs, unwrapped and baked (object space) at several map sizes, rendered offscreen on OSMesa/llvmpipe from
// four cameras and compared with the high-poly mesh lit per pixel (effects/per-pixel) from the same cameras.
//   render.csv: kind, triangles, map size -> frame time (process CPU ms per frame: llvmpipe's threads
//     included; and wall ms), PSNR (RGB, over the four images) and DSSIM = 1 - mean SSIM (luminance, 8x8
//     windows at a stride of 4, the constants of Wang et al. 2004), the same two over the pixels that are
//     foreground in both images (shading error without the silhouette), bake seconds.
// Besides the object-space maps, each LOD gets a MikkTSpace tangent-space map (1024^2, baked in the MikkTSpace
// mode like `nmkit pipeline`) drawn with tangent-space-pixel: kind lod-tangent-map with the exact MikkTSpace
// decode (MIKKTSPACE), lod-tangent-map-renormalised with the same map through the renormalised frame.
// --model ring: the procedural embossed ring's high-poly (geometry/procedural.h) at 1280 x 448 quads
// (1.15M triangles) instead, written to render_ring.csv.
// Usage: suite_render [--quick] --out DIR [--images DIR] [--model bunny|ring] [--high FILE]
#include <algorithm>
#include <memory>
#include <set>
#include <vector>

#include <fmt/format.h>

#include "bake/baker.h"
#include "geometry/mikktspace_tangents.h"
#include "geometry/normals.h"
#include "geometry/procedural.h"
#include "geometry/simplify.h"
#include "geometry/uv_atlas.h"
#include "gl/context.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "render/camera.h"
#include "render/renderer.h"
#include "suite_common.h"

namespace {

constexpr int kSize = 512;
constexpr float kYaws[] = {50.0f, 140.0f, 230.0f, 320.0f};
constexpr float kPitch = 20.0f;

struct Frames {
    std::vector<nm::Image> images;
    double wallMs = 0, cpuMs = 0;
};

// Warm-up frame per camera (llvmpipe compiles shader variants on first use), then `repeat` timed frames.
Frames renderAll(nm::gl::Context& gl, nm::render::Renderer& r, const std::vector<nm::render::Camera>& cameras, int repeat) {
    Frames f;
    for (const auto& c : cameras) f.images.push_back(r.renderImage(c, {}));
    const suite::Timer t;
    for (int i = 0; i < repeat; ++i)
        for (const auto& c : cameras) {
            r.render(c, {});
            gl.present();
        }
    const double frames = double(repeat) * double(cameras.size());
    f.wallMs = 1000.0 * t.wall() / frames;
    f.cpuMs = 1000.0 * t.cpu() / frames;
    return f;
}

double luma(const float* p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }

struct ImageError {
    double psnr = 0, dssim = 0;
    // The same over pixels that are foreground in both images (shading alone, silhouettes left out).
    double psnrInterior = 0, dssimInterior = 0;
};

bool foreground(const float* p) {
    const glm::vec3 bg = nm::render::Lighting{}.background;
    return std::abs(p[0] - bg.x) > 2e-3f || std::abs(p[1] - bg.y) > 2e-3f || std::abs(p[2] - bg.z) > 2e-3f;
}

ImageError compare(const std::vector<nm::Image>& a, const std::vector<nm::Image>& ref) {
    double squared[2] = {0, 0}, count[2] = {0, 0}, ssimSum[2] = {0, 0}, windows[2] = {0, 0};
    const double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    for (std::size_t k = 0; k < a.size(); ++k) {
        const nm::Image &x = a[k], &y = ref[k];
        for (int j = 0; j < x.height; ++j)
            for (int i = 0; i < x.width; ++i) {
                const bool inside = foreground(x.at(i, j)) && foreground(y.at(i, j));
                for (int c = 0; c < 3; ++c) {
                    const double d = double(x.at(i, j)[c]) - y.at(i, j)[c];
                    for (int m = 0; m < (inside ? 2 : 1); ++m) squared[m] += d * d, count[m] += 1;
                }
            }
        for (int j = 0; j + 8 <= x.height; j += 4)
            for (int i = 0; i + 8 <= x.width; i += 4) {
                double mx = 0, my = 0, sxx = 0, syy = 0, sxy = 0;
                bool inside = true;
                for (int v = 0; v < 8; ++v)
                    for (int u = 0; u < 8; ++u) {
                        const float *px = x.at(i + u, j + v), *py = y.at(i + u, j + v);
                        inside = inside && foreground(px) && foreground(py);
                        const double lx = luma(px), ly = luma(py);
                        mx += lx, my += ly, sxx += lx * lx, syy += ly * ly, sxy += lx * ly;
                    }
                mx /= 64, my /= 64;
                const double vx = sxx / 64 - mx * mx, vy = syy / 64 - my * my, cxy = sxy / 64 - mx * my;
                const double ssim = ((2 * mx * my + c1) * (2 * cxy + c2)) / ((mx * mx + my * my + c1) * (vx + vy + c2));
                for (int m = 0; m < (inside ? 2 : 1); ++m) ssimSum[m] += ssim, windows[m] += 1;
            }
    }
    auto psnr = [](double sq, double n) { return sq > 0 ? 10.0 * std::log10(n / sq) : 99.0; };
    ImageError e;
    e.psnr = psnr(squared[0], count[0]);
    e.dssim = 1.0 - ssimSum[0] / windows[0];
    e.psnrInterior = psnr(squared[1], count[1]);
    e.dssimInterior = windows[1] > 0 ? 1.0 - ssimSum[1] / windows[1] : 0.0;
    return e;
}

std::string errorColumns(const ImageError& e) {
    return fmt::format("{:.3f},{:.5f},{:.3f},{:.5f}", e.psnr, e.dssim, e.psnrInterior, e.dssimInterior);
}

}  // namespace

int main(int argc, char** argv) try {
    const bool quick = suite::hasFlag(argc, argv, "--quick");
    const std::filesystem::path out = suite::optionValue(argc, argv, "--out", "docs/bench");
    const std::string images = suite::optionValue(argc, argv, "--images", "");
    const std::filesystem::path highPath =
        suite::optionValue(argc, argv, "--high", std::string(NMKIT_SHARED_DATA) + "/models/stanford-bunny.obj");
    const int repeat = quick ? 2 : 8;
    const std::vector<int> lods = quick ? std::vector<int>{500, 1000, 2000, 4800, 10000}
                                        : std::vector<int>{500, 1000, 2000, 4800, 10000, 20000};
    const std::vector<int> mapSizes = quick ? std::vector<int>{256, 512, 1024} : std::vector<int>{256, 512, 1024, 2048};

    const std::string model = suite::optionValue(argc, argv, "--model", "bunny");
    if (model != "bunny" && model != "ring") throw nm::Error("--model: expected bunny or ring, got '" + model + "'");
    nm::Mesh high = model == "ring" ? nm::procedural::makeEmbossedRingHighPoly(1280, 448) : nm::readMesh(highPath);
    if (!high.hasNormals()) nm::computeSmoothNormals(high);
    auto gl = nm::gl::createOffscreenContext(kSize, kSize, 1);
    gl->makeCurrent();
    std::fprintf(stderr, "suite_render: %s, %zu triangles, %dx%d, %s\n",
                 model == "ring" ? "procedural embossed ring" : highPath.string().c_str(), high.triangleCount(),
                 kSize, kSize, gl->description().c_str());
    nm::render::Renderer renderer(*gl);
    std::vector<nm::render::Camera> cameras;
    for (float yaw : kYaws) cameras.push_back(nm::render::Camera::framing(high, 1.0f, yaw, kPitch));

    auto draw = [&](const nm::Mesh& mesh, const char* effect, const nm::Image* map) {
        renderer.setMesh(mesh);
        if (map) renderer.setTexture("normal-map", *map);
        renderer.setEffect(effect);
        return renderAll(*gl, renderer, cameras, repeat);
    };
    auto save = [&](const Frames& f, const std::string& name) {
        if (!images.empty()) nm::writeImage(std::filesystem::path(images) / (model + "-" + name + ".png"), f.images[0]);
    };

    std::string csv = "kind,triangles,map_size,frame_cpu_ms,frame_wall_ms,psnr_db,dssim,psnr_interior_db,dssim_interior,bake_s\n";
    const Frames reference = draw(high, "per-pixel", nullptr);
    save(reference, "high-phong");
    csv += fmt::format("high-phong-reference,{},0,{:.3f},{:.3f},99,0,99,0,0\n", high.triangleCount(), reference.cpuMs,
                       reference.wallMs);
    const Frames highGouraud = draw(high, "gouraud", nullptr);
    save(highGouraud, "high-gouraud");
    ImageError e = compare(highGouraud.images, reference.images);
    csv += fmt::format("high-gouraud,{},0,{:.3f},{:.3f},{},0\n", high.triangleCount(), highGouraud.cpuMs,
                       highGouraud.wallMs, errorColumns(e));
    std::fprintf(stderr, "  high phong %.1f cpu-ms; high gouraud %.1f cpu-ms, PSNR %.2f dB, DSSIM %.4f\n", reference.cpuMs,
                 highGouraud.cpuMs, e.psnr, e.dssim);

    for (int lod : lods) {
        nm::SimplifyOptions so;
        so.targetTriangles = static_cast<std::size_t>(lod);
        nm::UnwrapOptions uo;
        uo.size = 512;
        uo.padding = 4;
        nm::Mesh low = nm::unwrap(nm::simplify(high, so).mesh, uo).mesh;
        const std::size_t tris = low.triangleCount();
        // Kinds lod-gouraud (per vertex) and lod-phong (effects/per-pixel), no map.
        for (const char* effect : {"gouraud", "per-pixel"}) {
            const bool perPixel = std::string(effect) == "per-pixel";
            const Frames f = draw(low, effect, nullptr);
            e = compare(f.images, reference.images);
            csv += fmt::format("lod-{},{},0,{:.3f},{:.3f},{},0\n", perPixel ? "phong" : "gouraud", tris, f.cpuMs, f.wallMs,
                               errorColumns(e));
            if (perPixel) save(f, fmt::format("lod{}-phong", lod));
        }
        for (int size : mapSizes) {
            nm::bake::BakeOptions s;
            s.width = s.height = size;
            s.space = nm::bake::Space::Object;
            s.dilate = 16;
            nm::bake::Stats stats;
            const nm::bake::Maps maps = nm::bake::bake(low, high, s, &stats);
            const nm::Image map = nm::bake::encodeVectors(maps.normals, maps.coverage, glm::vec3(0.5f));
            const Frames f = draw(low, "object-space", &map);
            e = compare(f.images, reference.images);
            csv += fmt::format("lod-map,{},{},{:.3f},{:.3f},{},{:.3f}\n", tris, size, f.cpuMs, f.wallMs, errorColumns(e),
                               stats.seconds);
            std::fprintf(stderr, "  lod %5zu + %4d^2 map: %.1f cpu-ms, PSNR %.2f dB, DSSIM %.4f, interior %.2f dB / %.4f (bake %.2f s)\n",
                         tris, size, f.cpuMs, e.psnr, e.dssim, e.psnrInterior, e.dssimInterior, stats.seconds);
            if (size == 1024) save(f, fmt::format("lod{}-map{}", lod, size));
        }
        {
            constexpr int kTangentMapSize = 1024;
            nm::Mesh mikk = low;
            nm::computeMikkTSpaceTangents(mikk);
            nm::bake::BakeOptions s;
            s.width = s.height = kTangentMapSize;
            s.space = nm::bake::Space::Tangent;
            s.tangents = nm::TangentConvention::MikkTSpace;
            s.dilate = 16;
            nm::bake::Stats stats;
            const nm::bake::Maps maps = nm::bake::bake(mikk, high, s, &stats);
            renderer.setMesh(mikk);
            renderer.setTexture("tangent-normal-map", nm::bake::encodeVectors(maps.normals, maps.coverage, {0.5f, 0.5f, 1.0f}));
            renderer.setTangentConvention(nm::TangentConvention::MikkTSpace);
            const std::set<std::string> renormalised{"PER_PIXEL_TBN", "SPECULAR"};
            for (const bool exact : {true, false}) {
                if (exact) renderer.setEffectForMaterial("tangent-space-pixel");
                else renderer.setEffect("tangent-space-pixel", &renormalised);
                const Frames f = renderAll(*gl, renderer, cameras, repeat);
                e = compare(f.images, reference.images);
                csv += fmt::format("lod-tangent-map{},{},{},{:.3f},{:.3f},{},{:.3f}\n", exact ? "" : "-renormalised", tris,
                                   kTangentMapSize, f.cpuMs, f.wallMs, errorColumns(e), stats.seconds);
                std::fprintf(stderr, "  lod %5zu + %4d^2 MikkTSpace tangent map, %s decode: %.1f cpu-ms, PSNR %.2f dB, DSSIM %.4f, interior %.2f dB / %.4f\n",
                             tris, kTangentMapSize, exact ? "exact" : "renormalised", f.cpuMs, e.psnr, e.dssim, e.psnrInterior,
                             e.dssimInterior);
                if (exact) save(f, fmt::format("lod{}-tangent-map{}", lod, kTangentMapSize));
            }
            renderer.setTangentConvention(nm::TangentConvention::Nmkit);
        }
    }
    suite::writeCsv(out / (model == "ring" ? "render_ring.csv" : "render.csv"), csv);
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "suite_render: %s\n", e.what());
    return 1;
}
