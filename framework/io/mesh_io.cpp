#include "io/mesh_io.h"

#include <algorithm>

#include "core/error.h"
#include "core/path_util.h"
#include "io/gltf.h"
#include "io/nmf.h"
#include "io/obj.h"
#include "io/ply.h"

namespace nm {

Mesh readMesh(const std::filesystem::path& path) {
    const std::string ext = lowerExtension(path);
    if (ext == ".nmf") return readNmf(path);
    if (ext == ".obj") return readObj(path);
    if (ext == ".ply") return readPly(path);
    if (ext == ".gltf" || ext == ".glb") return readGltf(path);
    fail(path, "unknown mesh format '" + ext + "' (expected .nmf, .obj, .ply, .gltf or .glb)");
}

void writeMesh(const std::filesystem::path& path, const Mesh& mesh) {
    const std::string ext = lowerExtension(path);
    if (ext == ".nmf") return writeNmf(path, mesh);
    if (ext == ".obj") return writeObj(path, mesh);
    if (ext == ".ply") return writePly(path, mesh);
    if (ext == ".gltf" || ext == ".glb") return writeGltf(path, mesh);
    fail(path, "unknown mesh format '" + ext + "' (expected .nmf, .obj, .ply, .gltf or .glb)");
}

}  // namespace nm
