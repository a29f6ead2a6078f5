#include "core/mesh.h"

#include <cmath>
#include <fmt/format.h>
#include <limits>

#include "core/error.h"

namespace nm {

Bounds Mesh::bounds() const {
    Bounds b;
    if (positions.empty()) return b;
    b.min = glm::vec3(std::numeric_limits<float>::max());
    b.max = glm::vec3(-std::numeric_limits<float>::max());
    for (const glm::vec3& p : positions) {
        b.min = glm::min(b.min, p);
        b.max = glm::max(b.max, p);
    }
    return b;
}

namespace {

template <typename Vec>
void checkFinite(const std::vector<Vec>& values, const char* what, const std::string& source) {
    for (std::size_t i = 0; i < values.size(); ++i)
        for (int c = 0; c < Vec::length(); ++c)
            if (!std::isfinite(values[i][c]))
                fail(source, fmt::format("{} of vertex {} is not a finite number", what, i));
}

void checkLength(std::size_t size, std::size_t vertices, const char* what, const std::string& source) {
    if (size != 0 && size != vertices)
        fail(source, fmt::format("{} {} entries for {} vertices; expected none or one per vertex", what, size,
                                 vertices));
}

}  // namespace

void validate(const Mesh& mesh, const std::string& source) {
    if (mesh.positions.empty() || mesh.indices.empty()) fail(source, "the mesh has no triangles");
    if (mesh.indices.size() % 3 != 0)
        fail(source, fmt::format("{} indices is not a whole number of triangles", mesh.indices.size()));
    const std::size_t n = mesh.vertexCount();
    checkLength(mesh.normals.size(), n, "normals:", source);
    checkLength(mesh.uvs.size(), n, "uvs:", source);
    checkLength(mesh.tangents.size(), n, "tangents:", source);
    checkLength(mesh.bitangents.size(), n, "bitangents:", source);
    for (std::size_t i = 0; i < mesh.indices.size(); ++i)
        if (mesh.indices[i] >= n)
            fail(source, fmt::format("triangle {} refers to vertex {}, but there are only {} vertices", i / 3,
                                     mesh.indices[i], n));
    checkFinite(mesh.positions, "position", source);
    checkFinite(mesh.normals, "normal", source);
    checkFinite(mesh.uvs, "uv", source);
    checkFinite(mesh.tangents, "tangent", source);
    checkFinite(mesh.bitangents, "bitangent", source);
}

}  // namespace nm
