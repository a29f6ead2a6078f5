// Demo 2: the same bunny with an object-space map (left) and a tangent-space map lit the article's
// way (right: light and eye moved into tangent space per vertex). They should look alike; the
// tangent-space map can be tiled, mirrored and reused on deforming meshes, the object-space one cannot.
#include "app/demo_scenes.h"
#include "app/viewer.h"
#include "render/scene.h"

int main(int argc, char** argv) {
    nm::app::ViewerOptions options;
    options.title = "nmkit demo 02: object space vs tangent space";
    options.split = true;
    options.splitLeft = "object-space";
    options.splitRight = "tangent-space";
    options.effect = "tangent-space";
    return nm::app::runViewerMain(argc, argv, "Object-space (left) against tangent-space normal mapping (right).", options, [] {
        if (auto bunny = nm::app::bakedBunny(NMKIT_SHARED_DATA, {.objectSpace = true, .tangentSpace = true}))
            return std::move(*bunny);
        return nm::app::SceneData::from(nm::render::defaultScene());
    });
}
