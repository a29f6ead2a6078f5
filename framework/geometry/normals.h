#pragma once
#include "core/mesh.h"

namespace nm {

// Replaces mesh.normals with area-weighted vertex normals. Vertices at the same position (bit for bit,
// e.g. copies split at uv seams) share one normal so seams stay smooth. A vertex whose triangles all
// have zero area gets (0, 0, 1). Throws nm::Error when the mesh has no triangles. Call before
// computeTangentFrames (existing tangent frames are left as they were).
void computeSmoothNormals(Mesh& mesh);

}  // namespace nm
