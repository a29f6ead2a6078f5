#include "io/mesh_io.h"

#include <algorithm>

#include "core/error.h"
#include "core/path_util.h"
#include "io/nmf.h"
#include "io/ply.h"

namespace nm {

Mesh readMesh(const std::filesystem::path& path) {
    const std::string ext = lowerExtension(path);
    if (ext == ".nmf") return readNmf(path);
    if (ext == ".ply") return readPly(path);
    fail(path, "unknown mesh format '" + ext + "' (expected .nmf or .ply)");
}

void writeMesh(const std::filesystem::path& path, const Mesh& mesh) {
    const std::string ext = lowerExtension(path);
    if (ext == ".nmf") return writeNmf(path, mesh);
    if (ext == ".ply") return writePly(path, mesh);
    fail(path, "unknown mesh format '" + ext + "' (expected .nmf or .ply)");
}

}  // namespace nm
