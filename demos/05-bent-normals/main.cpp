// Demo 5: diffuse environment light looked up with bent normals (right) against occlusion alone
// (left): the bent normal points where the open sky is, so creases take the colour of what they see.
#include "app/demo_scenes.h"
#include "app/viewer.h"
#include "render/scene.h"

int main(int argc, char** argv) {
    nm::app::ViewerOptions options;
    options.title = "nmkit demo 05: bent normals";
    options.split = true;
    options.splitLeft = "occlusion";
    options.splitRight = "bent-normal";
    options.effect = "bent-normal";
    return nm::app::runViewerMain(argc, argv, "Bent normals with a diffuse environment (right) against occlusion only (left).", options, [] {
        if (auto bunny = nm::app::bakedBunny(NMKIT_SHARED_DATA, {.tangentSpace = true, .occlusion = true}))
            return std::move(*bunny);
        return nm::app::SceneData::from(nm::render::defaultScene());
    });
}
