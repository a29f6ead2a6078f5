// Demo 5: diffuse environment light looked up with bent normals (right) against occlusion alone
// (left): the bent normal points where the open sky is, so creases take the colour of what they see.
#include "demo_scenes.h"

int main(int argc, char** argv) {
    return nm::demos::runSplitDemo(argc, argv, {
        .title = "nmkit demo 05: bent normals",
        .summary = "Bent normals with a diffuse environment (right) against occlusion only (left).",
        .left = "occlusion",
        .right = "bent-normal",
        .bunny = nm::demos::BunnyMaps{.tangentSpace = true, .occlusion = true},
        .sharedDataDir = NMKIT_SHARED_DATA,
    });
}
