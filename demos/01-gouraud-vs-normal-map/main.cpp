// Demo 1, the article's first figure: the same low-poly mesh lit per vertex (left) and with its
// normal map (right). Drag to orbit; every viewer key works (h for help).
#include "app/demo_scenes.h"
#include "app/viewer.h"

int main(int argc, char** argv) {
    nm::app::ViewerOptions options;
    options.title = "nmkit demo 01: gouraud vs normal map";
    options.split = true;
    return nm::app::runViewerMain(argc, argv,
                                  "Gouraud shading (left) against normal mapping (right) on one low-poly mesh.", options,
                                  [] { return nm::app::bunnyOrDefaultScene(NMKIT_SHARED_DATA); });
}
