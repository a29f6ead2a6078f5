#pragma once
// Stanford PLY: ASCII and binary (little and big endian) in; binary little endian out.
// Reads vertex x y z, optional nx ny nz and uv (s t, u v or texture_u texture_v), and the face
// element's vertex_indices (or vertex_index) lists; polygons are triangulated as fans and every
// other element or property is skipped by its declared type.
#include <filesystem>

#include "core/mesh.h"

namespace nm {

// Throws nm::Error naming the file and the line (ASCII) or byte offset (binary) on bad input.
Mesh readPly(const std::filesystem::path& path);

// Binary little endian with positions, normals and uvs (s t) when present; written atomically.
void writePly(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace nm
