// nmkit view: the interactive viewer (framework/app) on a mesh and its maps, or on the built-in
// default scene. Keys and mouse as in `h`; every key action prints one line for scripts and tests.
#include <string>
#include <vector>

#include "app/viewer.h"
#include "command.h"
#include "core/args.h"
#include "io/image.h"
#include "render/scene.h"

namespace {

int runView(int argc, char** argv) {
    std::string meshPath, normalMap;
    std::vector<std::string> maps(4);
    nm::app::ViewerOptions options;
    nm::ArgParser parser(argv[0],
                         "Show a mesh and its maps in a window (default: the built-in procedural scene).\n"
                         "Maps are ROLE=IMAGE (roles as effects/*.effect declare them) or IMAGE for the normal-map role.\n\n"
                         "keys:\n" + nm::app::Viewer::keyHelp());
    parser.positional("MESH", "mesh file (default: the built-in procedural scene)", &meshPath, false);
    for (std::size_t i = 0; i < maps.size(); ++i)
        parser.positional("MAP", "map as ROLE=IMAGE or IMAGE (normal-map)", &maps[i], false);
    parser.option("--normal-map", "IMG", "object-space normal map for the mesh (same as MAP normal-map=IMG)",
                  [&](const std::string& v) { normalMap = v; });
    nm::app::addViewerOptions(parser, options);
    if (!parser.parse(argc, argv)) return 0;

    std::erase(maps, std::string());
    if (!normalMap.empty()) maps.push_back("normal-map=" + normalMap);
    // Read while the viewer makes its window (nm::app::Viewer's loading constructor).
    auto makeScene = [meshPath, maps, tangents = options.tangents] {
        if (!meshPath.empty()) return nm::app::loadScene(meshPath, maps);
        nm::app::SceneData scene = nm::app::SceneData::from(nm::render::defaultScene());
        if (tangents == "mikktspace") {  // the built-in frames are nmkit's: made anew when read
            scene.mesh.tangents.clear();
            scene.mesh.bitangents.clear();
        }
        for (const auto& m : maps) {
            auto [role, path] = nm::app::parseMapArgument(m);
            scene.maps[role] = nm::readImage(path);
        }
        return scene;
    };
    nm::app::Viewer viewer(makeScene, options);
    return viewer.run();
}

}  // namespace

NMKIT_COMMAND("view", "interactive viewer: 1-9 effects, split screen, wireframe, normals, help on h", runView);
