#pragma once
// Scenes the tutorial demos show. Maps are baked by `nmkit bake` (the nmkit binary beside the demo)
// on the first run and cached; without the data or the baker a demo falls back to the built-in
// procedural scene and says so.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "app/viewer.h"

namespace nm::app {

// $NMKIT_CACHE_DIR, else <folder of the running program>/../cache (build/cache in a build tree).
std::filesystem::path cacheDir();

// The cached map `name` (e.g. "bunny-object.png"): baked once with
// `nmkit bake LOW HIGH <bakeArguments> -o CACHE/name` when it or one of `alsoWritten` (files the
// arguments make the baker write into the cache, e.g. --occlusion-out) is missing. nullopt (after
// printing why) when the inputs or the bake command are missing or the bake fails. In
// bakeArguments "{cache}" stands for the cache folder.
std::optional<std::filesystem::path> cachedBake(const std::filesystem::path& low, const std::filesystem::path& high,
                                                const std::string& bakeArguments, const std::string& name,
                                                const std::vector<std::string>& alsoWritten = {});

// Which baked maps bakedBunny() provides.
struct BunnyMaps {
    bool objectSpace = false;   // "normal-map", 1024^2
    bool tangentSpace = false;  // "tangent-normal-map", 1024^2
    bool occlusion = false;     // "occlusion-map" and "bent-normal-map" (tangent space), 512^2, 48 rays
};
// The low-poly bunny with the maps asked for, baked from the full bunny in sharedDataDir/models;
// nullopt when the data or the baker is missing.
std::optional<SceneData> bakedBunny(const std::filesystem::path& sharedDataDir, const BunnyMaps& maps);

// The low-poly Stanford bunny (bunny-low-4800.obj from sharedDataDir/models) with the maps asked for,
// baked from the full bunny; the default procedural scene when either is unavailable.
SceneData bunnyOrDefaultScene(const std::filesystem::path& sharedDataDir, const BunnyMaps& maps = {.objectSpace = true});

// One tutorial demo: a split screen of two effects, starting on the right-hand one.
struct SplitDemo {
    std::string title;
    std::string summary;                // the --help line
    std::string left = "gouraud";
    std::string right = "";             // empty: the scene's best normal-mapped effect
    std::optional<BunnyMaps> bunny = std::nullopt;  // the baked bunny with these maps; the built-in scene without
    float startZoom = 1.0f;
    std::filesystem::path sharedDataDir = {};  // where the bunny comes from
};
// Parses the viewer options (the demo's settings are their defaults) and runs the viewer.
int runSplitDemo(int argc, char** argv, const SplitDemo& demo);

}  // namespace nm::app
