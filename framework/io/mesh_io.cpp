#include "io/mesh_io.h"

#include <algorithm>

#include "core/error.h"
#include "core/path_util.h"
#include "io/gltf.h"
#include "io/nmf.h"
#include "io/ply.h"

namespace nm {

Mesh readMesh(const std::filesystem::path& path) {
    const std::string ext = lowerExtension(path);
    if (ext == ".nmf") return readNmf(path);
    if (ext == ".ply") return readPly(path);
    if (ext == ".gltf" || ext == ".glb") return readGltf(path);
    fail(path, "unknown mesh format '" + ext + "' (expected .nmf, .ply, .gltf or .glb)");
}

void writeMesh(const std::filesystem::path& path, const Mesh& mesh) {
    const std::string ext = lowerExtension(path);
    if (ext == ".nmf") return writeNmf(path, mesh);
    if (ext == ".ply") return writePly(path, mesh);
    if (ext == ".gltf" || ext == ".glb") return writeGltf(path, mesh);
    fail(path, "unknown mesh format '" + ext + "' (expected .nmf, .ply, .gltf or .glb)");
}

}  // namespace nm
