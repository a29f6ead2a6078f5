#include "app/demo_scenes.h"

#include <cstdio>
#include <cstdlib>
#include <system_error>

#include <fmt/format.h>

#include "geometry/normals.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "render/scene.h"

namespace nm::app {
namespace {

std::filesystem::path programDir() {
    std::error_code error;
    const auto self = std::filesystem::read_symlink("/proc/self/exe", error);
    return error ? std::filesystem::current_path() : self.parent_path();
}

std::string quoted(const std::filesystem::path& p) {
    std::string s = "'";
    for (char c : p.string()) s += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return s + "'";
}

}  // namespace

std::filesystem::path cacheDir() {
    if (const char* dir = std::getenv("NMKIT_CACHE_DIR"); dir && *dir) return dir;
    return programDir().parent_path() / "cache";
}

std::optional<std::filesystem::path> cachedBake(const std::filesystem::path& low, const std::filesystem::path& high,
                                                const std::string& bakeArguments, const std::string& name,
                                                const std::vector<std::string>& alsoWritten) {
    const std::filesystem::path dir = cacheDir(), out = dir / name;
    auto cached = [&] {
        if (!std::filesystem::exists(out)) return false;
        for (const auto& other : alsoWritten)
            if (!std::filesystem::exists(dir / other)) return false;
        return true;
    };
    if (cached()) return out;
    if (!std::filesystem::exists(low) || !std::filesystem::exists(high)) {
        std::printf("demo: %s or %s is missing; no %s\n", low.c_str(), high.c_str(), name.c_str());
        return std::nullopt;
    }
    std::string arguments = bakeArguments;
    for (std::size_t at; (at = arguments.find("{cache}")) != std::string::npos;) arguments.replace(at, 7, quoted(dir));
    const std::filesystem::path nmkit = programDir() / "nmkit";
    std::filesystem::create_directories(dir);
    const std::string command =
        fmt::format("{} bake {} {} {} -o {} >&2", quoted(nmkit), quoted(low), quoted(high), arguments, quoted(out));
    std::printf("demo: baking %s once (cached in %s)\n", name.c_str(), dir.c_str());
    std::fflush(stdout);
    if (std::system(command.c_str()) != 0 || !cached()) {
        std::printf("demo: could not bake %s (is `nmkit bake` built?)\n", name.c_str());
        return std::nullopt;
    }
    return out;
}

std::optional<SceneData> bakedBunny(const std::filesystem::path& sharedDataDir, const BunnyMaps& maps) {
    const auto low = sharedDataDir / "models/bunny-low-4800.obj";
    const auto high = sharedDataDir / "models/stanford-bunny.obj";
    SceneData scene;
    scene.name = "bunny, 4,800 triangles (Stanford 3D Scanning Repository)";
    scene.yawDeg = 20.0f;
    scene.pitchDeg = 10.0f;
    if (maps.objectSpace) {
        const auto map = cachedBake(low, high, "--space object --size 1024", "bunny-object-1024.png");
        if (!map) return std::nullopt;
        scene.maps["normal-map"] = readImage(*map);
    }
    if (maps.tangentSpace) {
        const auto map = cachedBake(low, high, "--space tangent --size 1024", "bunny-tangent-1024.png");
        if (!map) return std::nullopt;
        scene.maps["tangent-normal-map"] = readImage(*map);
    }
    if (maps.occlusion) {
        const auto map = cachedBake(low, high,
                                    "--space tangent --size 512 --occlusion 48 --bent 48 "
                                    "--occlusion-out {cache}/bunny-occlusion-512.png --bent-out {cache}/bunny-bent-512.png",
                                    "bunny-tangent-512.png", {"bunny-occlusion-512.png", "bunny-bent-512.png"});
        if (!map) return std::nullopt;
        scene.maps["occlusion-map"] = readImage(cacheDir() / "bunny-occlusion-512.png");
        scene.maps["bent-normal-map"] = readImage(cacheDir() / "bunny-bent-512.png");
    }
    scene.mesh = readMesh(low);
    if (!scene.mesh.hasNormals()) computeSmoothNormals(scene.mesh);
    return scene;
}

SceneData bunnyOrDefaultScene(const std::filesystem::path& sharedDataDir, const BunnyMaps& maps) {
    if (auto bunny = bakedBunny(sharedDataDir, maps)) return std::move(*bunny);
    std::printf("demo: showing the built-in procedural scene instead\n");
    return SceneData::from(render::defaultScene());
}

int runSplitDemo(int argc, char** argv, const SplitDemo& demo) {
    ViewerOptions options;
    options.title = demo.title;
    options.split = true;
    options.splitLeft = demo.left;
    options.splitRight = demo.right;
    options.effect = demo.right;
    options.startZoom = demo.startZoom;
    return runViewerMain(argc, argv, demo.summary, options, [&demo] {
        if (demo.bunny) return bunnyOrDefaultScene(demo.sharedDataDir, *demo.bunny);
        return SceneData::from(render::defaultScene());
    });
}

}  // namespace nm::app
