// Demo 4: ambient light darkened by the baked occlusion map (right) against plain ambient (left).
// Turn the light with the arrow keys: occlusion only dims the ambient part, never the direct light.
#include "demo_scenes.h"

int main(int argc, char** argv) {
    return nm::demos::runSplitDemo(argc, argv, {
        .title = "nmkit demo 04: occlusion",
        .summary = "Occlusion-darkened ambient light (right) against plain ambient (left).",
        .left = "tangent-space-pixel",
        .right = "occlusion",
        .bunny = nm::demos::BunnyMaps{.tangentSpace = true, .occlusion = true},
        .sharedDataDir = NMKIT_SHARED_DATA,
    });
}
