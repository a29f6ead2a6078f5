// Demo 3: a tangent-space map plus a tiled detail map that fades in as the camera comes close
// (left: without detail, right: with). Zoom with the wheel or the right button to watch it appear.
#include "app/viewer.h"
#include "render/scene.h"

int main(int argc, char** argv) {
    nm::app::ViewerOptions options;
    options.title = "nmkit demo 03: detail maps";
    options.split = true;
    options.splitLeft = "tangent-space-pixel";
    options.splitRight = "detail";
    options.effect = "detail";
    options.startZoom = 0.62f;
    return nm::app::runViewerMain(argc, argv, "Tiled detail maps fading in up close (right) against none (left).", options,
                                  [] { return nm::app::SceneData::from(nm::render::defaultScene()); });
}
