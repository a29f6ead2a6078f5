// nmkit render: one offscreen frame (OSMesa) of a mesh with an effect, written as an image.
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

struct RenderOptions {
    std::string mesh, normalMap, effect, output;
    int width = 1024, height = 768, samples = 4;
    std::optional<float> yaw, pitch;
    nm::render::Lighting lighting;
};

nm::ArgParser makeParser(const char* program, const char* summary, RenderOptions& o, bool withMesh) {
    nm::ArgParser p(program, summary);
    if (withMesh) p.positional("MESH", "mesh file (default: the built-in procedural scene)", &o.mesh, false);
    p.option("--normal-map", "IMG", "object-space normal map for the mesh", [&](const std::string& v) { o.normalMap = v; })
        .option("--effect", "NAME", "effect from effects/ (gouraud, object-space; default: object-space with a map)",
                [&](const std::string& v) { o.effect = v; })
        .option("--size", "WxH", "image size in pixels (default 1024x768)",
                [&](const std::string& v) { nm::parseSize("--size", v, o.width, o.height); })
        .option("--samples", "N", "multisample antialiasing samples per pixel (default 4, 1 = off)",
                [&](const std::string& v) { o.samples = nm::parseInt("--samples", v, 1, 16); })
        .option("--yaw", "DEG", "orbit around the vertical axis (default: a three-quarter view)", [&](const std::string& v) { o.yaw = nm::parseFloat("--yaw", v); })
        .option("--pitch", "DEG", "orbit up (+) or down (-), within +-89 (default: from slightly above)",
                [&](const std::string& v) { o.pitch = nm::parseFloat("--pitch", v); })
        .option("--light", "X,Y,Z", "direction towards the light in camera space (x right, y up, z to the viewer)",
                [&](const std::string& v) {
                    float d[3];
                    nm::parseVec3("--light", v, d);
                    if (d[0] == 0 && d[1] == 0 && d[2] == 0) throw nm::Error("--light: the direction must not be zero");
                    o.lighting.toLightView = {d[0], d[1], d[2]};
                })
        .option("--background", "R,G,B", "clear colour, each in [0,1]",
                [&](const std::string& v) {
                    float c[3];
                    nm::parseVec3("--background", v, c);
                    for (float x : c)
                        if (x < 0 || x > 1) throw nm::Error(fmt::format("--background: components must be in [0,1], got '{}'", v));
                    o.lighting.background = {c[0], c[1], c[2]};
                })
        .option("-o", "OUT", "output image (.png, .tga, .exr, ...)", [&](const std::string& v) { o.output = v; });
    return p;
}

int renderWith(RenderOptions& o) {
    if (o.output.empty()) throw nm::Error("missing -o OUT (the image to write)");
    // A misspelt effect is reported before any work.
    if (!o.effect.empty()) nm::render::loadEffect(nm::render::defaultEffectsDir(), o.effect);
    nm::render::Scene scene;
    if (o.mesh.empty()) {
        scene = nm::render::defaultScene();
    } else {
        scene.name = o.mesh;
        scene.mesh = nm::readMesh(o.mesh);
        if (!scene.mesh.hasNormals()) nm::computeSmoothNormals(scene.mesh);  // per-vertex lighting needs them
    }
    if (!o.normalMap.empty()) scene.normalMap = nm::readImage(o.normalMap);
    const std::string effectName = o.effect.empty() ? scene.defaultEffect() : o.effect;

    // Catch input mistakes before creating a context.
    const auto effect = nm::render::loadEffect(nm::render::defaultEffectsDir(), effectName);
    for (const auto& t : effect.texturesFor(effect.resolveFeatures()))
        if (t.role == "normal-map" && !scene.normalMap)
            throw nm::Error(fmt::format("effect '{}' needs an object-space normal map: pass --normal-map IMG", effectName));

    auto context = nm::gl::createOffscreenContext(o.width, o.height, o.samples);
    nm::render::Renderer renderer(*context);
    renderer.setMesh(scene.mesh);
    if (scene.normalMap) renderer.setTexture("normal-map", *scene.normalMap);
    renderer.setEffect(effectName);
    try {
        renderer.checkInputs();
    } catch (const nm::Error& e) {
        throw nm::Error(fmt::format("{}: {}", scene.name, e.what()));
    }
    const float aspect = static_cast<float>(o.width) / static_cast<float>(o.height);
    const auto camera = nm::render::Camera::fit(scene.mesh, aspect, o.yaw.value_or(scene.defaultYawDeg),
                                                    o.pitch.value_or(scene.defaultPitchDeg));
    nm::Image rgba = renderer.renderImage(camera, o.lighting);
    nm::Image rgb(rgba.width, rgba.height, 3);
    for (std::size_t i = 0, n = static_cast<std::size_t>(rgba.width) * rgba.height; i < n; ++i)
        for (int c = 0; c < 3; ++c) rgb.pixels[i * 3 + c] = rgba.pixels[i * 4 + c];
    nm::writeImage(o.output, rgb);
    std::printf("wrote %s (%dx%d, %s, effect %s, %s)\n", o.output.c_str(), o.width, o.height, scene.name.c_str(),
                effectName.c_str(), context->description().c_str());
    return 0;
}

int runRender(int argc, char** argv) {
    RenderOptions o;
    auto parser = makeParser(argv[0], "Render a mesh offscreen (OSMesa) with an effect and write the image.\n"
                                      "Without MESH it renders the built-in procedural scene.", o, true);
    if (!parser.parse(argc, argv)) return 0;
    return renderWith(o);
}

int runDemo(int argc, char** argv) {
    RenderOptions o;
    o.output = "out/default-scene.png";
    auto parser = makeParser(argv[0], "Render the built-in procedural scene offscreen (default -o out/default-scene.png).",
                             o, false);
    if (!parser.parse(argc, argv)) return 0;
    std::filesystem::path out(o.output);
    if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
    return renderWith(o);
}

}  // namespace

NMKIT_COMMAND("render", "render a mesh offscreen with an effect (gouraud, object-space) to an image", runRender);
NMKIT_COMMAND("demo", "render the built-in procedural scene to out/default-scene.png", runDemo);
