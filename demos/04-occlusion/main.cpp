// Demo 4: ambient light darkened by the baked occlusion map (right) against plain ambient (left).
// Turn the light with the arrow keys: occlusion only dims the ambient part, never the direct light.
#include "app/demo_scenes.h"
#include "app/viewer.h"
#include "render/scene.h"

int main(int argc, char** argv) {
    nm::app::ViewerOptions options;
    options.title = "nmkit demo 04: occlusion";
    options.split = true;
    options.splitLeft = "tangent-space-pixel";
    options.splitRight = "occlusion";
    options.effect = "occlusion";
    return nm::app::runViewerMain(argc, argv, "Occlusion-darkened ambient light (right) against plain ambient (left).", options, [] {
        if (auto bunny = nm::app::bakedBunny(NMKIT_SHARED_DATA, {.tangentSpace = true, .occlusion = true}))
            return std::move(*bunny);
        return nm::app::SceneData::from(nm::render::defaultScene());
    });
}
