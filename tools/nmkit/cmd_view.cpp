// nmkit view: the same renderer in a GLFW window. Drag to orbit, wheel to zoom, 1/2 switch
// gouraud/object-space, q or Esc quits. Each key action prints one line (tests drive it that way).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>

#include <fmt/format.h>

#include "command.h"
#include "core/args.h"
#include "core/error.h"
#include "geometry/normals.h"
#include "gl/context.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "render/renderer.h"
#include "render/scene.h"

namespace {

int runView(int argc, char** argv) {
    std::string meshPath, normalMapPath, effect, screenshot;
    int width = 1024, height = 768, frames = 0, samples = 4;
    nm::ArgParser parser(argv[0], "Show a mesh in a window (default: the built-in procedural scene).\n"
                                  "Drag with the left button to orbit, wheel to zoom, 1 = gouraud, 2 = object-space, "
                                  "q / Esc = quit.");
    parser.positional("MESH", "mesh file (default: the built-in procedural scene)", &meshPath, false)
        .option("--normal-map", "IMG", "object-space normal map for the mesh", [&](const std::string& v) { normalMapPath = v; })
        .option("--effect", "NAME", "effect to start with", [&](const std::string& v) { effect = v; })
        .option("--size", "WxH", "window size (default 1024x768)",
                [&](const std::string& v) { nm::parseSize("--size", v, width, height); })
        .option("--samples", "N", "multisample antialiasing samples per pixel (default 4, 1 = off)",
                [&](const std::string& v) { samples = nm::parseInt("--samples", v, 1, 16); })
        .option("--frames", "N", "quit after N frames (for scripted runs)",
                [&](const std::string& v) { frames = nm::parseInt("--frames", v, 1, 1000000); })
        .option("--screenshot", "OUT", "write the first frame to an image", [&](const std::string& v) { screenshot = v; });
    if (!parser.parse(argc, argv)) return 0;

    nm::render::Scene scene;
    if (meshPath.empty()) {
        scene = nm::render::defaultScene();
    } else {
        scene.name = meshPath;
        scene.mesh = nm::readMesh(meshPath);
        if (!scene.mesh.hasNormals()) nm::computeSmoothNormals(scene.mesh);  // per-vertex lighting needs them
    }
    if (!normalMapPath.empty()) scene.normalMap = nm::readImage(normalMapPath);
    if (effect.empty()) effect = scene.defaultEffect();

    auto window = nm::gl::createWindow(width, height, "nmkit view", samples);
    nm::render::Renderer renderer(*window);
    renderer.setMesh(scene.mesh);
    if (scene.normalMap) renderer.setTexture("normal-map", *scene.normalMap);
    auto selectEffect = [&](const std::string& name) {
        if (name == "object-space" && !scene.normalMap) {
            std::printf("key: object-space needs a normal map (--normal-map IMG); staying with %s\n",
                        renderer.effect().name.c_str());
            return;
        }
        renderer.setEffect(name);
        renderer.checkInputs();
        window->setTitle(fmt::format("nmkit view - {} - {}", scene.name, name));
    };
    if (effect == "object-space" && !scene.normalMap)
        throw nm::Error("effect 'object-space' needs an object-space normal map: pass --normal-map IMG");
    renderer.setEffect(effect);
    renderer.checkInputs();
    window->setTitle(fmt::format("nmkit view - {} - {}", scene.name, effect));

    const float aspect = static_cast<float>(width) / static_cast<float>(height);
    // Orbit-safe framing: the bounding sphere stays inside the view at any angle.
    nm::render::Camera camera = nm::render::Camera::framing(scene.mesh, aspect, scene.defaultYawDeg, scene.defaultPitchDeg);
    const float homeDistance = camera.distance;
    nm::render::Lighting lighting;
    bool dirty = true;

    nm::gl::Window::Callbacks callbacks;
    callbacks.onKey = [&](int key) {
        switch (key) {
            case '1':
                selectEffect("gouraud");
                std::printf("key 1: effect %s\n", renderer.effect().name.c_str());
                break;
            case '2':
                selectEffect("object-space");
                std::printf("key 2: effect %s\n", renderer.effect().name.c_str());
                break;
            case 'Q':
            case nm::gl::Window::KeyEscape:
                std::printf("key %s: quit\n", key == 'Q' ? "q" : "Esc");
                window->requestClose();
                break;
            default: return;
        }
        std::fflush(stdout);
        dirty = true;
    };
    callbacks.onDrag = [&](double dx, double dy) {
        camera.orbit(static_cast<float>(-dx) * 0.4f, static_cast<float>(dy) * 0.4f);
        dirty = true;
    };
    callbacks.onScroll = [&](double offset) {
        camera.distance = std::clamp(camera.distance * std::pow(0.9f, static_cast<float>(offset)), homeDistance * 0.2f,
                                     homeDistance * 5.0f);
        camera.nearPlane = camera.distance * 0.01f;
        camera.farPlane = camera.distance + 3.0f * homeDistance;
        dirty = true;
    };
    callbacks.onResize = [&](int, int) { dirty = true; };
    window->setCallbacks(std::move(callbacks));

    std::printf("viewing %s with %s (%s)\n", scene.name.c_str(), effect.c_str(), window->description().c_str());
    std::printf("drag: orbit, wheel: zoom, 1: gouraud, 2: object-space, q / Esc: quit\n");
    int frame = 0;
    while (!window->shouldClose()) {
        if (dirty || frames > 0) {
            renderer.render(camera, lighting);
            if (frame == 0 && !screenshot.empty()) {
                // Read before present(): the back buffer is undefined after a swap.
                nm::Image rgba = window->readback();
                nm::Image rgb(rgba.width, rgba.height, 3);
                for (std::size_t i = 0, n = static_cast<std::size_t>(rgba.width) * rgba.height; i < n; ++i)
                    for (int c = 0; c < 3; ++c) rgb.pixels[i * 3 + c] = rgba.pixels[i * 4 + c];
                nm::writeImage(screenshot, rgb);
                std::printf("wrote %s\n", screenshot.c_str());
            }
            window->present();
            dirty = false;
            if (++frame == 1) std::printf("first frame\n");
            std::fflush(stdout);
            if (frames > 0 && frame >= frames) break;
        }
        if (frames > 0) window->pollEvents();
        else window->waitEvents(0.1);
    }
    return 0;
}

}  // namespace

NMKIT_COMMAND("view", "show a mesh in a window: orbit with the mouse, 1/2 switch gouraud/object-space", runView);
