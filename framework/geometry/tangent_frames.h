#pragma once
#include "core/mesh.h"

namespace nm {

// Fills mesh.tangents (xyz unit tangent along +u, w = handedness ±1) and mesh.bitangents, one per vertex.
//
// Each triangle's tangent and bitangent come from its uv derivatives (Lengyel), normalised and weighted by
// the corner angle, and are summed over the triangles that share a vertex's position, normal and uv
// (bit for bit, so duplicate vertices share one frame). A triangle's handedness is the sign of its uv
// area seen from the vertex normal; a vertex used by triangles of both handedness (mirrored uvs) is split
// in two: the original index keeps the handedness of its first triangle and a copy appended after the
// existing vertices takes the other, with indices rewritten. Uv seams need no work: their vertices
// already differ in uv.
//
// The tangent is Gram-Schmidt orthogonalised against the normal and normalised; the bitangent is
// w * cross(N, T) (orthonormal, so w is recovered as sign(dot(cross(N, T), B)) when read back).
// Triangles of zero area or zero uv area add nothing. A vertex with no contribution gets a fixed
// fallback: T = the coordinate axis least aligned with N, orthogonalised against N, and w = +1.
// Never writes a NaN. Requires normals and uvs; throws nm::Error otherwise.
void computeTangentFrames(Mesh& mesh);

}  // namespace nm
