// Demo 1, the article's first figure: the same low-poly mesh lit per vertex (left) and with its
// normal map (right). Drag to orbit; every viewer key works (h for help).
#include "demo_scenes.h"

int main(int argc, char** argv) {
    return nm::demos::runSplitDemo(argc, argv, {
        .title = "nmkit demo 01: gouraud vs normal map",
        .summary = "Gouraud shading (left) against normal mapping (right) on one low-poly mesh.",
        .left = "gouraud",
        .bunny = nm::demos::BunnyMaps{.objectSpace = true},
        .sharedDataDir = NMKIT_SHARED_DATA,
    });
}
