// Frame time on OSMesa/llvmpipe at 1024x768: the ATI car and the procedural default scene, per
// effect. Wall-clock per frame (llvmpipe renders on its own threads), including glFinish.
#include <filesystem>

#include <benchmark/benchmark.h>

#include "gl/context.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace {

constexpr int kWidth = 1024, kHeight = 768;

nm::gl::Context& context() {
    static auto c = nm::gl::createOffscreenContext(kWidth, kHeight);
    return *c;
}

const nm::render::Scene* carScene() {
    static const auto scene = []() -> std::optional<nm::render::Scene> {
        const std::filesystem::path dir = std::filesystem::path(NMKIT_SHARED_DATA) / "ati";
        if (!std::filesystem::exists(dir / "CarLow.nmf")) return std::nullopt;
        nm::render::Scene s;
        s.name = "CarLow";
        s.mesh = nm::readMesh(dir / "CarLow.nmf");
        s.normalMap = nm::readImage(dir / "CarNormalsWS.tga");
        return s;
    }();
    return scene ? &*scene : nullptr;
}

const nm::render::Scene* defaultScene() {
    static const nm::render::Scene scene = nm::render::defaultScene();
    return &scene;
}

void renderFrames(benchmark::State& state, const nm::render::Scene* scene, const char* effect) {
    if (!scene) {
        state.SkipWithError("shared data ../shared/data/ati not present");
        return;
    }
    nm::render::Renderer renderer(context());
    renderer.setMesh(scene->mesh);
    if (scene->normalMap) renderer.setTexture("normal-map", *scene->normalMap);
    renderer.setEffect(effect);
    const auto camera = nm::render::Camera::fit(scene->mesh, float(kWidth) / kHeight, scene->defaultYawDeg,
                                                scene->defaultPitchDeg);
    renderer.render(camera, {});  // first frame compiles llvmpipe's shader variants
    context().present();
    for (auto _ : state) {
        renderer.render(camera, {});
        context().present();
    }
    state.counters["triangles"] = static_cast<double>(scene->mesh.triangleCount());
}

void BM_CarGouraud(benchmark::State& s) { renderFrames(s, carScene(), "gouraud"); }
void BM_CarObjectSpace(benchmark::State& s) { renderFrames(s, carScene(), "object-space"); }
void BM_DefaultSceneGouraud(benchmark::State& s) { renderFrames(s, defaultScene(), "gouraud"); }
void BM_DefaultSceneObjectSpace(benchmark::State& s) { renderFrames(s, defaultScene(), "object-space"); }

}  // namespace

BENCHMARK(BM_CarGouraud)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CarObjectSpace)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DefaultSceneGouraud)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DefaultSceneObjectSpace)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
