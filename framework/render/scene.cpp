#include "render/scene.h"

#include "geometry/procedural.h"

namespace nm::render {

Scene defaultScene() {
    procedural::EmbossedRing ring = procedural::makeEmbossedRing();
    Scene scene;
    scene.name = "embossed ring (procedural)";
    scene.mesh = std::move(ring.mesh);
    scene.normalMap = std::move(ring.objectNormalMap);
    // A three-quarter view shows both the relief and the low-poly silhouette.
    scene.defaultYawDeg = 30.0f;
    scene.defaultPitchDeg = 25.0f;
    return scene;
}

}  // namespace nm::render
