#pragma once
// What one render shows: a mesh, the images its material uses, and a default effect.
#include <optional>
#include <string>

#include "core/mesh.h"
#include "io/image.h"

namespace nm::render {

struct Scene {
    std::string name;
    Mesh mesh;
    std::optional<Image> normalMap;  // object-space normal map ("normal-map" texture role)
    // A three-quarter view from the +X+Z side shows shape better than a straight-on one.
    float defaultYawDeg = 50.0f;
    float defaultPitchDeg = 20.0f;

    // object-space when there is a normal map, else gouraud.
    std::string defaultEffect() const { return normalMap ? "object-space" : "gouraud"; }
};

// The built-in scene that needs no download: the procedural embossed ring (geometry/procedural.h).
Scene defaultScene();

}  // namespace nm::render
