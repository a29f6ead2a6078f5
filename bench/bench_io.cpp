// Mesh reading speed on real files (MB/s): run build/bin/bench_io.
#include <filesystem>

#include <benchmark/benchmark.h>

#include "io/mesh_io.h"

static void readMeshFile(benchmark::State& state, const char* relative) {
    std::filesystem::path path = std::filesystem::path(NMKIT_SHARED_DATA) / relative;
    if (!std::filesystem::exists(path)) {
        state.SkipWithError("shared data not present");
        return;
    }
    const auto bytes = static_cast<std::int64_t>(std::filesystem::file_size(path));
    for (auto _ : state) benchmark::DoNotOptimize(nm::readMesh(path));
    state.SetBytesProcessed(state.iterations() * bytes);
}

BENCHMARK_CAPTURE(readMeshFile, nmf_AddedBumpH, "ati/AddedBumpH.nmf")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(readMeshFile, obj_stanford_bunny, "models/stanford-bunny.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(readMeshFile, obj_beast, "models/beast.obj")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(readMeshFile, obj_bunny_low_4800, "models/bunny-low-4800.obj")->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();
