// Demo 6: texture-space subsurface scattering. The light entering each texel of the uv layout is
// gathered per vertex through a diffusion kernel and added to the direct light (right), against
// per-vertex lighting (left): light bleeds past the terminator into the shadowed side.
#include "app/viewer.h"
#include "render/scene.h"

int main(int argc, char** argv) {
    nm::app::ViewerOptions options;
    options.title = "nmkit demo 06: subsurface scattering";
    options.split = true;
    options.splitLeft = "gouraud";
    options.splitRight = "subsurface";
    options.effect = "subsurface";
    return nm::app::runViewerMain(argc, argv, "Texture-space subsurface scattering (right) against per-vertex light (left).",
                                  options, [] { return nm::app::SceneData::from(nm::render::defaultScene()); });
}
