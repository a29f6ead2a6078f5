#include "support.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <typeinfo>
#include <unistd.h>

#include <fmt/format.h>

#include "core/error.h"
#include "geometry/normals.h"
#include "geometry/tangent_frames.h"
#include "io/mesh_io.h"

namespace nm::fuzz {

namespace {

const std::filesystem::path& scratchFolder() {
    static const std::filesystem::path folder = [] {
        const std::filesystem::path base =
            std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
        auto dir = base / fmt::format("nmkit-fuzz-{}", ::getpid());
        std::filesystem::create_directories(dir);
        std::atexit([] {
            std::error_code ec;
            std::filesystem::remove_all(scratchFolder(), ec);
        });
        return dir;
    }();
    return folder;
}

template <typename T>
bool sameBits(const std::vector<T>& a, const std::vector<T>& b) {
    return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(T)) == 0);
}

bool isUnit(const glm::vec3& v) { return std::abs(glm::length(v) - 1.0f) < 1e-4f; }

void checkRoundTrip(const Mesh& mesh, const std::filesystem::path& source) {
    const std::string ext = source.extension().string();
    const auto copy = scratchFolder() / ("roundtrip" + ext);
    writeMesh(copy, mesh);
    const Mesh back = readMesh(copy);
    // glTF flips v (1 - v) both ways and stores frames its own way: same shape, not the same bits.
    if (ext == ".gltf" || ext == ".glb") {
        if (back.vertexCount() != mesh.vertexCount() || back.indices != mesh.indices)
            bug(fmt::format("{}: writing the mesh and reading it back changed its shape", source.string()));
        return;
    }
    if (!sameBits(back.positions, mesh.positions) || !sameBits(back.normals, mesh.normals) ||
        !sameBits(back.uvs, mesh.uvs) || !sameBits(back.tangents, mesh.tangents) ||
        !sameBits(back.bitangents, mesh.bitangents) || !sameBits(back.indices, mesh.indices))
        bug(fmt::format("{}: writing the mesh and reading it back changed it ({} -> {} vertices, {} -> {} triangles)",
                        source.string(), mesh.vertexCount(), back.vertexCount(), mesh.triangleCount(),
                        back.triangleCount()));
}

// Smooth normals (when the file has none) and tangent frames (when it has uvs) on whatever a reader
// accepts: finite, unit, and the tangent orthogonal to the normal.
void checkGeometry(Mesh mesh, const std::filesystem::path& source) {
    if (!mesh.hasNormals()) {
        computeSmoothNormals(mesh);
        for (std::size_t v = 0; v < mesh.vertexCount(); ++v)
            if (!isUnit(mesh.normals[v])) bug(fmt::format("{}: smooth normal {} is not unit", source.string(), v));
    }
    if (!mesh.hasUvs()) return;
    computeTangentFrames(mesh);
    validate(mesh, source.string() + " after computeTangentFrames");
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        const glm::vec3 t(mesh.tangents[v]);
        const float w = mesh.tangents[v].w;
        const glm::vec3 n = mesh.normals[v];
        const double nl = glm::length(glm::dvec3(n));
        const bool orthogonal = !(nl > 0.0) || std::abs(glm::dot(glm::dvec3(t), glm::dvec3(n) / nl)) < 1e-4;
        if (!isUnit(t) || !isUnit(mesh.bitangents[v]) || (w != 1.0f && w != -1.0f) || !orthogonal)
            bug(fmt::format("{}: tangent frame {} is broken: T ({}, {}, {}) w {} B ({}, {}, {}) N ({}, {}, {})",
                            source.string(), v, t.x, t.y, t.z, w, mesh.bitangents[v].x, mesh.bitangents[v].y,
                            mesh.bitangents[v].z, n.x, n.y, n.z));
    }
}

}  // namespace

std::filesystem::path inputFile(const std::uint8_t* data, std::size_t size, const std::string& extension) {
    const auto path = scratchFolder() / ("input" + extension);
    std::FILE* f = std::fopen(path.c_str(), "wb");
    if (!f || std::fwrite(data, 1, size, f) != size || std::fclose(f) != 0) bug("cannot write " + path.string());
    return path;
}

void bug(const std::string& what) {
    std::fprintf(stderr, "nmkit fuzz: BUG: %s\n", what.c_str());
    std::fflush(stderr);
    std::abort();
}

void checkMesh(const Mesh& mesh, const std::filesystem::path& source) {
    try {
        validate(mesh, source.string());
    } catch (const Error& e) {
        bug(fmt::format("readMesh returned a mesh that fails validate: {}", e.what()));
    }
    try {
        checkRoundTrip(mesh, source);
        checkGeometry(mesh, source);
    } catch (const std::exception& e) {
        bug(fmt::format("a mesh readMesh accepted made {} throw: {}", typeid(e).name(), e.what()));
    }
}

void fuzzMeshReader(const std::uint8_t* data, std::size_t size, const std::string& extension) {
    const auto path = inputFile(data, size, extension);
    Mesh mesh;
    try {
        mesh = readMesh(path);
    } catch (const Error&) {
        return;  // bad input, reported properly
    } catch (const std::exception& e) {
        bug(fmt::format("readMesh threw {} instead of nm::Error: {}", typeid(e).name(), e.what()));
    }
    checkMesh(mesh, path);
}

}  // namespace nm::fuzz
