#pragma once
// The built-in default scene: a low-poly ring whose object-space normal map is computed
// analytically from a high-detail surface (embossed brick tiles with a rivet in each), so the
// renderer can show what normal mapping adds without any downloaded data.
#include "core/mesh.h"
#include "io/image.h"

namespace nm::procedural {

struct EmbossedRing {
    Mesh mesh;               // positions, normals and uvs of the smooth low-poly torus
    Image objectNormalMap;   // RGB, n * 0.5 + 0.5, texel centres at uv = ((x+.5)/W, 1-(y+.5)/H)
};

struct EmbossedRingOptions {
    int segmentsAround = 24;  // along u (the ring)
    int segmentsTube = 12;    // along v (the tube)
    int mapWidth = 1024;
    int mapHeight = 512;
};

// Torus in the XY plane (facing +Z), major radius 1, tube radius 0.4.
EmbossedRing makeEmbossedRing(const EmbossedRingOptions& options = {});

// The detailed surface the map encodes, at (u, v): position and unit outward normal.
glm::vec3 embossedRingPosition(double u, double v);
glm::vec3 embossedRingNormal(double u, double v);

}  // namespace nm::procedural
