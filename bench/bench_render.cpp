// Frame time on OSMesa/llvmpipe at 1024x768: the ATI car and the procedural default scene, per
// effect. Wall-clock per frame (llvmpipe renders on its own threads), including glFinish.
#include <filesystem>
#include <map>
#include <memory>
#include <optional>

#include <benchmark/benchmark.h>

#include "gl/context.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace {

constexpr int kWidth = 1024, kHeight = 768;

// One context per sample count (the argument of each benchmark: 1 = no antialiasing, 4 = nmkit render's default).
nm::gl::Context& context(int samples) {
    static std::map<int, std::unique_ptr<nm::gl::Context>> contexts;
    auto& c = contexts[samples];
    if (!c) c = nm::gl::createOffscreenContext(kWidth, kHeight, samples);
    c->makeCurrent();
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
    nm::gl::Context& gl = context(static_cast<int>(state.range(0)));
    nm::render::Renderer renderer(gl);
    renderer.setMesh(scene->mesh);
    if (scene->normalMap) renderer.setTexture("normal-map", *scene->normalMap);
    renderer.setEffect(effect);
    const auto camera = nm::render::Camera::fit(scene->mesh, float(kWidth) / kHeight, scene->defaultYawDeg,
                                                scene->defaultPitchDeg);
    renderer.render(camera, {});  // first frame compiles llvmpipe's shader variants
    gl.present();
    for (auto _ : state) {
        renderer.render(camera, {});
        gl.present();
    }
    state.counters["triangles"] = static_cast<double>(scene->mesh.triangleCount());
}

void BM_CarGouraud(benchmark::State& s) { renderFrames(s, carScene(), "gouraud"); }
void BM_CarObjectSpace(benchmark::State& s) { renderFrames(s, carScene(), "object-space"); }
void BM_DefaultSceneGouraud(benchmark::State& s) { renderFrames(s, defaultScene(), "gouraud"); }
void BM_DefaultSceneObjectSpace(benchmark::State& s) { renderFrames(s, defaultScene(), "object-space"); }

}  // namespace

BENCHMARK(BM_CarGouraud)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_CarObjectSpace)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DefaultSceneGouraud)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_DefaultSceneObjectSpace)->Arg(1)->Arg(4)->Unit(benchmark::kMillisecond)->UseRealTime();

BENCHMARK_MAIN();
