#include "render/scene.h"

#include "geometry/procedural.h"
#include "geometry/tangent_frames.h"
#include "render/renderer.h"
#include "render/sh_irradiance.h"

namespace nm::render {

Scene withOnlyMaps(const Scene& scene, const std::vector<std::string>& roles) {
    Scene s;
    s.name = scene.name;
    s.mesh = scene.mesh;
    s.defaultYawDeg = scene.defaultYawDeg;
    s.defaultPitchDeg = scene.defaultPitchDeg;
    s.tangents = scene.tangents;
    for (const std::string& r : roles) {
        if (r == "normal-map") s.normalMap = scene.normalMap;
        if (r == "tangent-normal-map") s.tangentNormalMap = scene.tangentNormalMap;
        if (r == "detail-map") s.detailMap = scene.detailMap;
        if (r == "occlusion-map") s.occlusionMap = scene.occlusionMap;
        if (r == "bent-normal-map") s.bentNormalMap = scene.bentNormalMap;
        if (r == "environment") s.environment = scene.environment;
    }
    return s;
}

void bindMaterial(Renderer& renderer, const Scene& scene) {
    if (scene.normalMap) renderer.setTexture("normal-map", *scene.normalMap);
    if (scene.tangentNormalMap) renderer.setTexture("tangent-normal-map", *scene.tangentNormalMap);
    if (scene.detailMap) renderer.setTexture("detail-map", *scene.detailMap);
    if (scene.occlusionMap) renderer.setTexture("occlusion-map", *scene.occlusionMap);
    if (scene.bentNormalMap) renderer.setTexture("bent-normal-map", *scene.bentNormalMap);
    renderer.setTangentConvention(scene.tangents);
    renderer.setEnvironment(scene.environment ? projectIrradiance(*scene.environment) : proceduralSkyIrradiance());
}

Scene defaultScene() {
    procedural::EmbossedRing ring = procedural::makeEmbossedRing();
    Scene scene;
    scene.name = "embossed ring (procedural)";
    scene.mesh = std::move(ring.mesh);
    computeTangentFrames(scene.mesh);
    scene.normalMap = std::move(ring.objectNormalMap);
    scene.tangentNormalMap = std::move(ring.tangentNormalMap);
    scene.occlusionMap = std::move(ring.occlusionMap);
    scene.bentNormalMap = std::move(ring.bentNormalMap);
    scene.detailMap = procedural::makeDetailNormalMap();
    // A three-quarter view shows both the relief and the low-poly silhouette.
    scene.defaultYawDeg = 30.0f;
    scene.defaultPitchDeg = 25.0f;
    return scene;
}

}  // namespace nm::render
