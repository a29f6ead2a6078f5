#pragma once
// ATI NormalMapper's NMF format: little-endian chunks `char id[4]; int32 size;` (size excludes the
// header). Chunk `NMF ` holds chunk `TRIS`: int32 count, then per triangle 3 positions, 3 normals and
// 3 uvs as float32. Unknown chunks are skipped by size at either level.
#include <filesystem>

#include "core/mesh.h"

namespace nm {

// Corners with bit-identical position, normal and uv become one vertex, so writeNmf of what readNmf
// returned reproduces the file's triangles byte for byte.
Mesh readNmf(const std::filesystem::path& path);

// Needs normals; a mesh without uvs is written with zero uvs. Written atomically.
void writeNmf(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace nm
