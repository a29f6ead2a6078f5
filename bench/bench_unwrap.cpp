// uv atlas quality and time on real meshes: run build/bin/bench_unwrap.
// Counters: utilisation (covered fraction of 1024^2), charts, L2 stretch, angle and area distortion.
// For scale: xatlas reached 0.54 utilisation with 56 charts on the 4.8k bunny (models/bunny-low-4800.obj).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "geometry/simplify.h"
#include "geometry/uv_atlas.h"
#include "io/mesh_io.h"

namespace {

nm::Mesh load(const char* relative, std::size_t triangles) {
    nm::Mesh mesh = nm::readMesh(std::filesystem::path(NMKIT_SHARED_DATA) / relative);
    if (triangles == 0) return mesh;
    nm::SimplifyOptions options;
    options.targetTriangles = triangles;
    return nm::simplify(mesh, options).mesh;
}

void unwrapMesh(benchmark::State& state, const char* relative, std::size_t triangles, int padding) {
    if (!std::filesystem::exists(std::filesystem::path(NMKIT_SHARED_DATA) / relative)) {
        state.SkipWithError("shared data not present");
        return;
    }
    const nm::Mesh mesh = load(relative, triangles);
    nm::UnwrapOptions options;
    options.size = 1024;
    options.padding = padding;
    nm::AtlasQuality q;
    for (auto _ : state) q = nm::unwrap(mesh, options).quality;
    state.counters["triangles"] = static_cast<double>(mesh.triangleCount());
    state.counters["utilisation"] = q.utilisation;
    state.counters["charts"] = static_cast<double>(q.charts);
    state.counters["L2_stretch"] = q.l2Stretch;
    state.counters["angle_dist"] = q.angleDistortion;
    state.counters["area_dist"] = q.areaDistortion;
}

// The --target-error calibration's pattern: one LOD at 128^2, 256^2 and 512^2, unwrapped from scratch each
// time or charted once and packed per size (the layouts are the same).
void threeSizes(benchmark::State& state, bool chartOnce) {
    if (!std::filesystem::exists(std::filesystem::path(NMKIT_SHARED_DATA) / "models/stanford-bunny.obj")) {
        state.SkipWithError("shared data not present");
        return;
    }
    const nm::Mesh mesh = load("models/stanford-bunny.obj", 2000);
    nm::UnwrapOptions options;
    double utilisation = 0.0;
    for (auto _ : state) {
        const nm::UvCharts charts = chartOnce ? nm::chartMesh(mesh, options) : nm::UvCharts{};
        for (int size : {128, 256, 512}) {
            options.size = size;
            utilisation = (chartOnce ? nm::packCharts(charts, options) : nm::unwrap(mesh, options)).quality.utilisation;
        }
    }
    state.counters["utilisation_512"] = utilisation;
}

}  // namespace

BENCHMARK_CAPTURE(threeSizes, bunny_2000_unwrap_each, false)->Unit(benchmark::kMillisecond)->Iterations(3);
BENCHMARK_CAPTURE(threeSizes, bunny_2000_chart_once, true)->Unit(benchmark::kMillisecond)->Iterations(3);

#define UNWRAP_CASE(name, file, triangles, padding)                                              \
    BENCHMARK_CAPTURE(unwrapMesh, name, file, triangles, padding)->Unit(benchmark::kSecond)->Iterations(1)

UNWRAP_CASE(bunny_4800_pad4, "models/stanford-bunny.obj", 4800, 4);
UNWRAP_CASE(bunny_4800_pad2, "models/stanford-bunny.obj", 4800, 2);
UNWRAP_CASE(xatlas_bunny_low_4800_pad4, "models/bunny-low-4800.obj", 0, 4);
UNWRAP_CASE(spot_pad4, "models/spot.obj", 0, 4);
UNWRAP_CASE(ogre_pad4, "models/ogre.obj", 0, 4);
UNWRAP_CASE(nefertiti_pad4, "models/nefertiti.obj", 0, 4);

BENCHMARK_MAIN();
