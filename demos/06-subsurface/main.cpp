// Demo 6: texture-space subsurface scattering. The light entering each texel of the uv layout is
// gathered per vertex through a diffusion kernel and added to the direct light (right), against
// per-vertex lighting (left): light bleeds past the terminator into the shadowed side.
#include "demo_scenes.h"

int main(int argc, char** argv) {
    return nm::demos::runSplitDemo(argc, argv, {
        .title = "nmkit demo 06: subsurface scattering",
        .summary = "Texture-space subsurface scattering (right) against per-vertex light (left).",
        .left = "gouraud",
        .right = "subsurface",
        .sharedDataDir = NMKIT_SHARED_DATA,
    });
}
