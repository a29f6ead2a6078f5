#include "geometry/normals.h"

#include <cmath>
#include <vector>

#include "core/bit_key.h"

namespace nm {

std::size_t groupByPosition(const std::vector<glm::vec3>& positions, std::vector<std::uint32_t>& groupOf) {
    // Open addressing over a power-of-two table of first vertices: a node-based map's allocations cost
    // ~10 ms for the 35k vertices of the bunny.
    const std::size_t n = positions.size();
    std::size_t capacity = 16;
    while (capacity < 2 * n) capacity *= 2;
    constexpr std::uint32_t kEmpty = ~0u;
    std::vector<std::uint32_t> firstVertex(capacity, kEmpty), groupOfSlot(capacity, 0);
    groupOf.resize(n);
    std::size_t groups = 0;
    for (std::size_t v = 0; v < n; ++v) {
        const glm::vec3 p = positions[v] + glm::vec3(0.0f);  // -0 and +0 are one position
        BitKey<3> key;
        key.set(0, &p.x, 3);
        std::size_t slot = BitKeyHash{}(key) & (capacity - 1);
        while (true) {
            const std::uint32_t first = firstVertex[slot];
            if (first == kEmpty) {
                firstVertex[slot] = static_cast<std::uint32_t>(v);
                groupOfSlot[slot] = static_cast<std::uint32_t>(groups);
                groupOf[v] = static_cast<std::uint32_t>(groups++);
                break;
            }
            const glm::vec3 q = positions[first] + glm::vec3(0.0f);
            BitKey<3> other;
            other.set(0, &q.x, 3);
            if (other == key) {
                groupOf[v] = groupOfSlot[slot];
                break;
            }
            slot = (slot + 1) & (capacity - 1);
        }
    }
    return groups;
}

void computeSmoothNormals(Mesh& mesh) {
    mesh.normals.clear();
    validate(mesh, "computeSmoothNormals");
    const std::size_t n = mesh.vertexCount();

    std::vector<std::uint32_t> groupOf;
    const std::size_t groups = groupByPosition(mesh.positions, groupOf);

    // The cross product's length is twice the triangle's area: summing it weights by area.
    std::vector<glm::dvec3> sum(groups, glm::dvec3(0.0));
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
