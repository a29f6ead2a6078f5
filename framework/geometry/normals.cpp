#include "geometry/normals.h"

#include <cmath>
#include <unordered_map>
#include <vector>

#include "core/bit_key.h"

namespace nm {

void computeSmoothNormals(Mesh& mesh) {
    mesh.normals.clear();
    validate(mesh, "computeSmoothNormals");
    const std::size_t n = mesh.vertexCount();

    std::unordered_map<BitKey<3>, std::uint32_t, BitKeyHash> groups;
    groups.reserve(n);
    std::vector<std::uint32_t> groupOf(n);
    for (std::size_t v = 0; v < n; ++v) {
        const glm::vec3 p = mesh.positions[v] + glm::vec3(0.0f);  // -0 and +0 are one position
        BitKey<3> key;
        key.set(0, &p.x, 3);
        groupOf[v] = groups.try_emplace(key, static_cast<std::uint32_t>(groups.size())).first->second;
    }

    // The cross product's length is twice the triangle's area: summing it weights by area.
    std::vector<glm::dvec3> sum(groups.size(), glm::dvec3(0.0));
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* tri = &mesh.indices[3 * t];
        const glm::dvec3 p0(mesh.positions[tri[0]]), p1(mesh.positions[tri[1]]), p2(mesh.positions[tri[2]]);
        const glm::dvec3 area2 = glm::cross(p1 - p0, p2 - p0);
        for (int c = 0; c < 3; ++c) sum[groupOf[tri[c]]] += area2;
    }

    mesh.normals.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
        const glm::dvec3& s = sum[groupOf[v]];
        const double length = glm::length(s);
        mesh.normals[v] = length > 0.0 && std::isfinite(length) ? glm::vec3(s / length) : glm::vec3(0, 0, 1);
    }
}

}  // namespace nm
