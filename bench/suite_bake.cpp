// Bake run time against error (bench/run.sh): a flat square over an analytic heightfield (1000^2 cells, not commensurate with the texel grids,
// 2M triangles, exact vertex normals).
//   bake_normals.csv: map size x samples per texel -> wall/CPU time, rays/s, mean / p99 angle against the
//     footprint-averaged exact normal (what supersampling converges to) on up to 128^2 texels, and the
//     same against the footprint-averaged normal of the high-poly mesh itself (without its faceting).
//   bake_occlusion_error.csv: occlusion rays -> RMSE against a 65,536-ray bake of the same texels
//     (a small map: the estimator's error per texel does not depend on the map size).
//   bake_occlusion_time.csv: map size x occlusion rays -> wall/CPU time, rays/s.
// Usage: suite_bake [--quick] --out DIR
#include <algorithm>
#include <map>
#include <vector>

#include <fmt/format.h>

#include "bake/baker.h"
#include "suite_common.h"

namespace {

constexpr int kAtiRays[] = {69, 149, 261, 581};

bool isAti(int rays) { return std::find(std::begin(kAtiRays), std::end(kAtiRays), rays) != std::end(kAtiRays); }

struct AngleError {
    double mean = 0, p99 = 0, max = 0;
};

AngleError summarise(std::vector<double> errors) {
    std::sort(errors.begin(), errors.end());
    AngleError e;
    for (double d : errors) e.mean += d;
    e.mean /= double(errors.size());
    e.p99 = errors[errors.size() * 99 / 100];
    e.max = errors.back();
    return e;
}

// The normal of the high-poly mesh itself at (x, y): vertex normals interpolated over the grid triangle
// (a, b, d) or (a, d, c) of suite::heightfieldMesh, then normalised as the baker does.
glm::dvec3 meshNormal(const nm::Mesh& high, int cells, double x, double y) {
    const int i = std::clamp(static_cast<int>(x * cells), 0, cells - 1), j = std::clamp(static_cast<int>(y * cells), 0, cells - 1);
    const double fx = x * cells - i, fy = y * cells - j;
    const std::size_t a = std::size_t(j) * (cells + 1) + i, b = a + 1, c = a + cells + 1, d = c + 1;
    auto n = [&](std::size_t v) { return glm::dvec3(high.normals[v]); };
    const glm::dvec3 r = fx >= fy ? (1 - fx) * n(a) + (fx - fy) * n(b) + fy * n(d) : (1 - fy) * n(a) + (fy - fx) * n(c) + fx * n(d);
    return glm::normalize(r);
}

// Against the exact normal (analytic truth, including the high-poly's own faceting) and against the
// high-poly mesh's interpolated normal (the baker's own error), both averaged over the texel footprint.
std::pair<AngleError, AngleError> normalError(const nm::bake::Maps& maps, const nm::Mesh& high, int cells) {
    const int size = maps.width, m = std::min(size, 128), q = 12;
    std::vector<double> errors, meshErrors;
    for (int j = 0; j < m; ++j)
        for (int i = 0; i < m; ++i) {
            const int x = i * size / m + size / (2 * m), y = j * size / m + size / (2 * m);
            glm::dvec3 mean(0.0), meshMean(0.0);
            for (int b = 0; b < q; ++b)
                for (int a = 0; a < q; ++a) {
                    const double u = (x + (a + 0.5) / q) / size, v = 1.0 - (y + (b + 0.5) / q) / size;
                    mean += suite::Heightfield::normal(u, v);
                    meshMean += meshNormal(high, cells, u, v);
                }
            const float* p = maps.normals.at(x, y);
            const glm::dvec3 baked = glm::normalize(glm::dvec3(p[0], p[1], p[2]));
            auto degrees = [&](const glm::dvec3& t) {
                return std::acos(std::clamp(glm::dot(glm::normalize(t), baked), -1.0, 1.0)) * 57.29577951308232;
            };
            errors.push_back(degrees(mean));
            meshErrors.push_back(degrees(meshMean));
        }
    return {summarise(errors), summarise(meshErrors)};
}

}  // namespace

int main(int argc, char** argv) try {
    const bool quick = suite::hasFlag(argc, argv, "--quick");
    const std::filesystem::path out = suite::optionValue(argc, argv, "--out", "docs/bench");
    const nm::Mesh low = suite::flatSquare();
    const int cells = 1000;
    const nm::Mesh high = suite::heightfieldMesh(cells);
    std::fprintf(stderr, "suite_bake: heightfield %zu triangles%s\n", high.triangleCount(), quick ? " (quick)" : "");

    nm::bake::BakeOptions base;
    base.space = nm::bake::Space::Object;
    base.dilate = 0;

    // Normals: size x samples, skipping the costliest corner in --quick.
    const std::vector<int> sizes = quick ? std::vector<int>{256, 512, 1024} : std::vector<int>{256, 512, 1024, 2048};
    const std::vector<int> samples{1, 5, 10, 17, 26, 37};
    const double maxSamples = quick ? 1024.0 * 1024.0 * 5 : 2048.0 * 2048.0 * 37;
    std::string csv = "size,samples,wall_s,cpu_s,rays,rays_per_s,mean_deg,p99_deg,max_deg,mesh_mean_deg,mesh_p99_deg\n";
    // The first row (an 8^2 map) is the fixed cost of a bake: mostly Embree's BVH build.
    for (int size : [&] { std::vector<int> v{8}; v.insert(v.end(), sizes.begin(), sizes.end()); return v; }())
        for (int k : samples) {
            if (double(size) * size * k > maxSamples || (size == 8 && k > 1)) continue;
            nm::bake::BakeOptions s = base;
            s.width = s.height = size;
            s.samples = k;
            nm::bake::Stats stats;
            const suite::Timer t;
            const nm::bake::Maps maps = nm::bake::bake(low, high, s, &stats);
            const double wall = t.wall(), cpu = t.cpu();
            const auto [e, em] = normalError(maps, high, cells);
            csv += fmt::format("{},{},{:.4f},{:.4f},{},{:.4g},{:.5f},{:.5f},{:.5f},{:.5f},{:.5f}\n", size, k, wall, cpu,
                               stats.rays, double(stats.rays) / wall, e.mean, e.p99, e.max, em.mean, em.p99);
            std::fprintf(stderr, "  normals %4d^2 x %2d: %.2f s wall, %.2f s cpu, mean %.4f p99 %.4f deg; vs mesh %.4f / %.4f\n",
                         size, k, wall, cpu, e.mean, e.p99, em.mean, em.p99);
        }
    suite::writeCsv(out / "bake_normals.csv", csv);

    // Occlusion error against the 65,536-ray reference on a small map.
    const int small = quick ? 32 : 64;
    auto occlusion = [&](int size, int rays, nm::bake::Stats* stats) {
        nm::bake::BakeOptions s = base;
        s.width = s.height = size;
        s.occlusionRays = rays;
        return nm::bake::bake(low, high, s, stats);
    };
    const suite::Timer tr;
    const nm::bake::Maps reference = occlusion(small, 65536, nullptr);
    std::fprintf(stderr, "  occlusion reference %d^2 x 65536 rays: %.1f s\n", small, tr.wall());
    std::map<int, double> rmseOf;
    csv = "rays,ati,rmse,max_abs\n";
    for (int rays : {8, 16, 32, 64, 69, 128, 149, 256, 261, 512, 581, 1024, 2048, 4096}) {
        const nm::bake::Maps maps = occlusion(small, rays, nullptr);
        double sum = 0, worst = 0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < maps.coverage.size(); ++i) {
            if (maps.coverage[i] != 1) continue;
            const double d = double(maps.occlusion.pixels[i]) - reference.occlusion.pixels[i];
            sum += d * d;
            worst = std::max(worst, std::abs(d));
            ++n;
        }
        rmseOf[rays] = std::sqrt(sum / double(n));
        csv += fmt::format("{},{},{:.6f},{:.6f}\n", rays, isAti(rays) ? 1 : 0, rmseOf[rays], worst);
    }
    suite::writeCsv(out / "bake_occlusion_error.csv", csv);

    // Occlusion time at full map sizes.
    csv = "size,rays,ati,wall_s,cpu_s,rays_total,rays_per_s,rmse\n";
    std::vector<std::pair<int, int>> cases;
    for (int rays : kAtiRays) cases.emplace_back(256, rays);
    if (!quick) {
        cases.emplace_back(256, 1024);
        cases.emplace_back(256, 4096);
        for (int rays : kAtiRays) cases.emplace_back(512, rays);
    }
    for (auto [size, rays] : cases) {
        nm::bake::Stats stats;
        const suite::Timer t;
        occlusion(size, rays, &stats);
        const double wall = t.wall(), cpu = t.cpu();
        const std::uint64_t total = stats.rays + stats.occlusionRays;
        csv += fmt::format("{},{},{},{:.4f},{:.4f},{},{:.4g},{:.6f}\n", size, rays, isAti(rays) ? 1 : 0, wall, cpu, total,
                           double(total) / wall, rmseOf.count(rays) ? rmseOf[rays] : 0.0);
        std::fprintf(stderr, "  occlusion %4d^2 x %4d rays: %.2f s wall, %.2f s cpu, %.3g rays/s\n", size, rays, wall, cpu,
                     double(total) / wall);
    }
    suite::writeCsv(out / "bake_occlusion_time.csv", csv);
    return 0;
} catch (const std::exception& e) {
    std::fprintf(stderr, "suite_bake: %s\n", e.what());
    return 1;
}
