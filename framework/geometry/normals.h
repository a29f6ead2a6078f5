#pragma once
#include <cstdint>
#include <vector>

#include "core/mesh.h"

namespace nm {

// Numbers the distinct positions (bit for bit; -0 and +0 are one) in order of first appearance:
// groupOf[v] is vertex v's number. Returns how many there are.
std::size_t groupByPosition(const std::vector<glm::vec3>& positions, std::vector<std::uint32_t>& groupOf);

// Replaces mesh.normals with area-weighted vertex normals. Vertices at the same position (bit for bit,
// e.g. copies split at uv seams) share one normal so seams stay smooth. A vertex whose triangles all
// have zero area gets (0, 0, 1). Throws nm::Error when the mesh has no triangles. Call before
// computeTangentFrames (existing tangent frames are left as they were).
void computeSmoothNormals(Mesh& mesh);

}  // namespace nm
