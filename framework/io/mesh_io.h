#pragma once
// Mesh files by extension: every format the framework reads or writes goes through here.
#include <filesystem>

#include "core/mesh.h"

namespace nm {

Mesh readMesh(const std::filesystem::path& path);
void writeMesh(const std::filesystem::path& path, const Mesh& mesh);

}  // namespace nm
