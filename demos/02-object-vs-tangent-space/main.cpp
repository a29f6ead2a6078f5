// Demo 2: the same bunny with an object-space map (left) and a tangent-space map lit the article's
// way (right: light and eye moved into tangent space per vertex). They should look alike; the
// tangent-space map can be tiled, mirrored and reused on deforming meshes, the object-space one cannot.
#include "demo_scenes.h"

int main(int argc, char** argv) {
    return nm::demos::runSplitDemo(argc, argv, {
        .title = "nmkit demo 02: object space vs tangent space",
        .summary = "Object-space (left) against tangent-space normal mapping (right).",
        .left = "object-space",
        .right = "tangent-space",
        .bunny = nm::demos::BunnyMaps{.objectSpace = true, .tangentSpace = true},
        .sharedDataDir = NMKIT_SHARED_DATA,
    });
}
