#pragma once
// What one render shows: a mesh, the images its material uses, and a default effect.
// The material is simply which maps are present; each map feeds the texture role named beside it,
// and effects turn features on from those roles (Renderer::setEffectForMaterial).
#include <initializer_list>
#include <optional>
#include <string>

#include "core/mesh.h"
#include "geometry/tangent_convention.h"
#include "core/image.h"

namespace nm::render {

class Renderer;

struct Scene {
    std::string name;
    Mesh mesh;
    std::optional<Image> normalMap;         // object-space normal map ("normal-map")
    std::optional<Image> tangentNormalMap;  // tangent-space normal map ("tangent-normal-map"; alpha may hold occlusion)
    std::optional<Image> detailMap;         // tiled tangent-space detail map ("detail-map")
    std::optional<Image> occlusionMap;      // ambient occlusion in R ("occlusion-map")
    std::optional<Image> bentNormalMap;     // tangent-space bent normals ("bent-normal-map")
    std::optional<Image> environment;       // equirectangular radiance; the procedural sky when absent
    // How mesh.tangents were made (or are to be made); MikkTSpace selects the exact decode (MIKKTSPACE).
    TangentConvention tangents = TangentConvention::Nmkit;
    // A three-quarter view from the +X+Z side shows shape better than a straight-on one.
    float defaultYawDeg = 50.0f;
    float defaultPitchDeg = 20.0f;

    // object-space when there is an object-space map, tangent-space with a tangent-space map (its
    // per-pixel frame under MikkTSpace, whose decode is per pixel by definition), else gouraud.
    std::string defaultEffect() const {
        if (normalMap) return "object-space";
        if (tangentNormalMap) return tangents == TangentConvention::MikkTSpace ? "tangent-space-pixel" : "tangent-space";
        return "gouraud";
    }
};

// A copy of `scene` keeping only the maps whose roles are named (e.g. "tangent-normal-map"), so a
// material turns on only those features; the environment is dropped too unless "environment" is named.
Scene withOnlyMaps(const Scene& scene, const std::vector<std::string>& roles);

// Uploads every map the scene has under its role, its environment's SH irradiance, and its tangent
// convention.
void bindMaterial(Renderer& renderer, const Scene& scene);

// The built-in scene that needs no download: the procedural embossed ring (geometry/procedural.h)
// with tangent frames and all its analytic maps (object- and tangent-space normals, occlusion,
// bent normals, a detail map).
Scene defaultScene();

}  // namespace nm::render
