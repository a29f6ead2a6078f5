#pragma once
// MikkTSpace-compatible tangent frames (the convention of glTF, Blender, Unity, Unreal, xNormal,
// Substance), implemented from Mikkelsen's published description: per triangle the uv-gradient
// tangent is projected into each corner's normal plane, normalised and weighted by the corner angle;
// corners are summed over the fan of triangles that share the vertex (same position, normal and uv)
// across edges and have the same uv orientation. The result does not depend on triangle or vertex order.
#include "core/mesh.h"

namespace nm {

// Fills mesh.tangents (unit xyz, w = +1 or -1: the sign of the uv area, bitangent = w * cross(N, T))
// and mesh.bitangents (= w * cross(N, T)). A vertex whose corners fall into several groups (mirrored
// uvs, or fans that meet only at the vertex) is split: the first group keeps the index, the others
// get copies appended after the existing vertices, with indices rewritten. Shaders interpolate the
// tangent unnormalised and normalise after transforming the map's normal, as MikkTSpace expects.
// Requires normals and uvs; throws nm::Error otherwise. Never writes a NaN.
void computeMikkTSpaceTangents(Mesh& mesh);

}  // namespace nm
