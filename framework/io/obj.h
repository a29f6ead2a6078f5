#pragma once
// Wavefront OBJ with the extended `vx` token of ATI's converter.
//
// Read: `v x y z [w]` (w and trailing vertex colours ignored), `vt u [v [w]]`, `vn x y z`,
// `vx nx ny nz bx by bz tx ty tz` (normal, bitangent, tangent), and `f` with corners `v`, `v/vt`,
// `v//n`, `v/vt/n`; indices are 1-based, negative ones count back from the last element defined so
// far. The third slot `n` refers to `vn` lines, or to `vx` lines in a file that has them (a file may
// not mix the two). Polygons are fan-triangulated. Every face must have the same slots present
// (all with vt or none, all with a third slot or none); a file that mixes them is rejected naming both
// lines. Each distinct (v, vt, n) tuple becomes one vertex, numbered in order of first use; unused
// `v` lines are dropped. `o`, `g`, `s`, `usemtl`, `mtllib`, `l`, `p` and any other unknown keyword
// are ignored without a warning (materials, groups and free-form geometry are not part of nm::Mesh).
// `#` starts a comment anywhere on a line; CRLF line ends are accepted.
//
// Errors name the file and line: bad or out-of-range indices, a wrong count of numbers, text that is
// not a number, NaN or infinite values, faces with fewer than 3 corners, a file without faces.
#include <filesystem>

#include "core/mesh.h"

namespace nm {

// A `vx` file yields normals, bitangents and tangents (w = sign(dot(cross(n, t), b)), +1 when zero);
// the comment line "# nmkit: tangents mikktspace" (which writeObj adds for such frames) marks them
// as MikkTSpace's (Mesh::tangentConvention).
Mesh readObj(const std::filesystem::path& path);

// Writes one `v`, `vt` (when the mesh has uvs) and `vn` per vertex, or `vx` instead of `vn` when the
// mesh has tangent frames, and faces `f a/a/a` (1-based). Vertices are written in the order the
// triangles first use them (unused ones are left out), which is how readObj numbers them: a mesh read
// from OBJ is written back unchanged, and rewriting a written file reproduces it byte for byte. Floats
// are written in their shortest form that reads back to the same bits. Written atomically.
void writeObj(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace nm
