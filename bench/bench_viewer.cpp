// Viewer start-up pieces on the bunny scene with its cached 1024^2 object-space map (bake it first:
// bench/viewer_startup.sh or demo-01 does): scene load, map upload, and the whole viewer to its
// first frame offscreen. bench/viewer_startup.sh times the real thing (a window, exec to first frame).
#include <filesystem>

#include <benchmark/benchmark.h>

#include "app/viewer.h"
#include "gl/context.h"
#include "io/image.h"
#include "render/renderer.h"

namespace {

const std::filesystem::path kLow = std::filesystem::path(NMKIT_SHARED_DATA) / "models/bunny-low-4800.obj";

std::filesystem::path cachedMap() {
    // The build tree's cache, as the demos and bench/viewer_startup.sh fill it.
    return std::filesystem::path(NMKIT_BUILD_DIR) / "cache/bunny-object-1024.png";
}

bool haveInputs(benchmark::State& state) {
    if (std::filesystem::exists(kLow) && std::filesystem::exists(cachedMap())) return true;
    state.SkipWithError("bunny or its cached map missing: run bench/viewer_startup.sh once");
    return false;
}

void BM_LoadBunnyScene(benchmark::State& state) {
    if (!haveInputs(state)) return;
    for (auto _ : state) benchmark::DoNotOptimize(nm::app::loadScene(kLow.string(), {cachedMap().string()}));
}

void BM_UploadMap1024(benchmark::State& state) {
    if (!haveInputs(state)) return;
    const nm::Image map = nm::readImage(cachedMap());
    auto context = nm::gl::createOffscreenContext(64, 64, 1);
    nm::render::Renderer renderer(*context);
    for (auto _ : state) renderer.setTexture("normal-map", map);
}

void BM_ViewerToFirstFrameOffscreen(benchmark::State& state) {
    if (!haveInputs(state)) return;
    nm::app::ViewerOptions options;
    options.offscreen = true;
    options.samples = static_cast<int>(state.range(0));
    for (auto _ : state) {
        nm::app::Viewer viewer(nm::app::loadScene(kLow.string(), {cachedMap().string()}), options);
        viewer.run();
    }
}

}  // namespace

BENCHMARK(BM_LoadBunnyScene)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_UploadMap1024)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_ViewerToFirstFrameOffscreen)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_MAIN();
