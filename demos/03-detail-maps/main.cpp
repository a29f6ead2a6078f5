// Demo 3: a tangent-space map plus a tiled detail map that fades in as the camera comes close
// (left: without detail, right: with). Zoom with the wheel or the right button to watch it appear.
#include "demo_scenes.h"

int main(int argc, char** argv) {
    return nm::demos::runSplitDemo(argc, argv, {
        .title = "nmkit demo 03: detail maps",
        .summary = "Tiled detail maps fading in up close (right) against none (left).",
        .left = "tangent-space-pixel",
        .right = "detail",
        .startZoom = 0.62f,
        .sharedDataDir = NMKIT_SHARED_DATA,
    });
}
