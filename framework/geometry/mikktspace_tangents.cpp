#include "geometry/mikktspace_tangents.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <numeric>
#include <unordered_map>

#include "core/error.h"
#include "core/union_find.h"
#include "geometry/frame_math.h"

namespace nm {

namespace {

struct CornerKey {
    glm::vec3 p, n;
    glm::vec2 uv;
    bool operator<(const CornerKey& o) const { return std::memcmp(this, &o, sizeof(CornerKey)) < 0; }
};

glm::dvec3 project(const glm::dvec3& v, const glm::dvec3& n) { return v - n * glm::dot(n, v); }

std::size_t nextCorner(std::size_t c) { return c - c % 3 + (c % 3 + 1) % 3; }
std::uint64_t edgeKey(std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; }

// Vertices identified by value, as MikkTSpace does: duplicates with equal position, normal and uv are
// one vertex.
struct ValueIds {
    std::vector<std::uint32_t> ofVertex;
    std::size_t count = 0;
};
ValueIds valueIds(const Mesh& mesh) {
    std::map<CornerKey, std::uint32_t> ids;
    ValueIds out;
    out.ofVertex.resize(mesh.vertexCount());
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) {
        CornerKey key{mesh.positions[v], mesh.normals[v], mesh.uvs[v]};
        out.ofVertex[v] = ids.emplace(key, static_cast<std::uint32_t>(ids.size())).first->second;
    }
    out.count = ids.size();
    return out;
}

// Per triangle: the uv-gradient tangent (unnormalised) and the orientation of its uv map.
struct FaceFrames {
    std::vector<glm::dvec3> tangent;
    std::vector<int> orientation;  // +1, -1, or 0 for a degenerate uv triangle
};
FaceFrames faceFrames(const Mesh& mesh) {
    const std::size_t tris = mesh.triangleCount();
    FaceFrames f{std::vector<glm::dvec3>(tris), std::vector<int>(tris)};
    for (std::size_t t = 0; t < tris; ++t) {
        const std::uint32_t* i = &mesh.indices[3 * t];
        const glm::dvec3 p0 = mesh.positions[i[0]], p1 = mesh.positions[i[1]], p2 = mesh.positions[i[2]];
        const glm::dvec2 t0 = mesh.uvs[i[0]], t1 = mesh.uvs[i[1]], t2 = mesh.uvs[i[2]];
        const glm::dvec3 d1 = p1 - p0, d2 = p2 - p0;
        const glm::dvec2 s1 = t1 - t0, s2 = t2 - t0;
        const double uvArea2 = s1.x * s2.y - s1.y * s2.x;
        f.orientation[t] = uvArea2 > 0 ? 1 : uvArea2 < 0 ? -1 : 0;
        // d(position)/du up to the positive factor 1/|uvArea2|, with the orientation's sign folded in.
        f.tangent[t] = (d1 * s2.y - d2 * s1.y) * (uvArea2 < 0 ? -1.0 : 1.0);
    }
    return f;
}

// Corners of one vertex join across shared edges whose two triangles have the same orientation;
// corners of degenerate uv triangles join the vertex's first real group instead of forcing a split.
UnionFind cornerGroups(const Mesh& mesh, const ValueIds& ids, const FaceFrames& faces) {
    const std::size_t corners = mesh.indices.size();
    auto idOf = [&](std::size_t corner) { return ids.ofVertex[mesh.indices[corner]]; };
    const std::vector<int>& orientation = faces.orientation;
    UnionFind groups(corners);
    std::unordered_map<std::uint64_t, std::vector<std::uint32_t>> edges;  // directed edge -> corner of its start
    for (std::size_t c = 0; c < corners; ++c) edges[edgeKey(idOf(c), idOf(nextCorner(c)))].push_back(static_cast<std::uint32_t>(c));
    for (const auto& [k, starts] : edges) {
        const std::uint32_t a = static_cast<std::uint32_t>(k >> 32), b = static_cast<std::uint32_t>(k);
        auto reverse = edges.find(edgeKey(b, a));
        if (starts.size() != 1 || reverse == edges.end() || reverse->second.size() != 1) continue;  // not manifold
        const std::uint32_t c = starts[0], r = reverse->second[0];
        const std::size_t t = c / 3, u = r / 3;
        if (orientation[t] != orientation[u] || orientation[t] == 0) continue;
        // Edge a->b in t is b->a in u: t's corner at a meets u's corner at a (the one after r), and
        // t's corner at b (after c) meets u's corner at b (r).
        groups.join(c, static_cast<std::uint32_t>(nextCorner(r)));
        groups.join(static_cast<std::uint32_t>(nextCorner(c)), r);
    }
    std::vector<std::uint32_t> firstReal(ids.count, UINT32_MAX);
    for (std::size_t c = 0; c < corners; ++c)
        if (orientation[c / 3] != 0 && firstReal[idOf(c)] == UINT32_MAX) firstReal[idOf(c)] = static_cast<std::uint32_t>(c);
    for (std::size_t c = 0; c < corners; ++c)
        if (orientation[c / 3] == 0 && firstReal[idOf(c)] != UINT32_MAX) groups.join(static_cast<std::uint32_t>(c), firstReal[idOf(c)]);
    return groups;
}

// Per group root: the face tangents projected into each corner's normal plane, normalised and
// weighted by the corner angle measured in that plane.
std::vector<glm::dvec3> groupTangentSums(const Mesh& mesh, const FaceFrames& faces, UnionFind& groups) {
    const std::size_t corners = mesh.indices.size();
    std::vector<glm::dvec3> sum(corners, glm::dvec3(0.0));
    for (std::size_t c = 0; c < corners; ++c) {
        const std::size_t t = c / 3, k = c % 3;
        if (faces.orientation[t] == 0) continue;
        const glm::dvec3 n = glm::normalize(glm::dvec3(mesh.normals[mesh.indices[c]]));
        const glm::dvec3 tangent = project(faces.tangent[t], n);
        const double len = glm::length(tangent);
        if (!(len > 0.0) || !std::isfinite(len)) continue;
        const glm::dvec3 p = mesh.positions[mesh.indices[c]];
        const glm::dvec3 e1 = project(glm::dvec3(mesh.positions[mesh.indices[3 * t + (k + 1) % 3]]) - p, n);
        const glm::dvec3 e2 = project(glm::dvec3(mesh.positions[mesh.indices[3 * t + (k + 2) % 3]]) - p, n);
        const double l1 = glm::length(e1), l2 = glm::length(e2);
        if (!(l1 > 0.0 && l2 > 0.0)) continue;
        const double angle = std::acos(std::clamp(glm::dot(e1, e2) / (l1 * l2), -1.0, 1.0));
        sum[groups.find(static_cast<std::uint32_t>(c))] += angle * tangent / len;
    }
    return sum;
}

// One output vertex per (input vertex, group); the group with the smallest corner keeps the index.
// Returns each output vertex's group root (UINT32_MAX: unreferenced).
std::vector<std::uint32_t> splitVerticesByGroup(Mesh& mesh, UnionFind& groups) {
    const std::size_t corners = mesh.indices.size();
    std::vector<std::uint32_t> outIndex(corners);
    std::unordered_map<std::uint64_t, std::uint32_t> made;
    std::vector<std::uint32_t> sourceOf(mesh.vertexCount());
    std::iota(sourceOf.begin(), sourceOf.end(), 0u);
    std::vector<std::uint32_t> rootOf(mesh.vertexCount(), UINT32_MAX);
    for (std::size_t c = 0; c < corners; ++c) {
        const std::uint32_t v = mesh.indices[c], root = groups.find(static_cast<std::uint32_t>(c));
        if (rootOf[v] == UINT32_MAX || rootOf[v] == root) {
            rootOf[v] = root;
            outIndex[c] = v;
            continue;
        }
        auto [it, inserted] = made.emplace(edgeKey(v, root), static_cast<std::uint32_t>(sourceOf.size()));
        if (inserted) {
            sourceOf.push_back(v);
            rootOf.push_back(root);
        }
        outIndex[c] = it->second;
    }
    const std::size_t total = sourceOf.size(), original = mesh.vertexCount();
    auto copy = [&](auto& attribute) {
        if (attribute.empty()) return;
        attribute.resize(total);
        for (std::size_t v = original; v < total; ++v) attribute[v] = attribute[sourceOf[v]];
    };
    copy(mesh.positions), copy(mesh.normals), copy(mesh.uvs);
    mesh.indices = outIndex;
    return rootOf;
}

}  // namespace

void computeMikkTSpaceTangents(Mesh& mesh) {
    validate(mesh, "MikkTSpace tangents");
    if (!mesh.hasNormals() || !mesh.hasUvs())
        throw Error("MikkTSpace tangents: the mesh needs normals and uvs");
    mesh.tangentConvention = TangentConvention::MikkTSpace;
    const std::size_t corners = mesh.indices.size();
    const FaceFrames faces = faceFrames(mesh);
    UnionFind groups = cornerGroups(mesh, valueIds(mesh), faces);
    std::vector<int> groupOrientation(corners, 0);  // all real triangles of a group share it
    for (std::size_t c = 0; c < corners; ++c)
        if (faces.orientation[c / 3] != 0) groupOrientation[groups.find(static_cast<std::uint32_t>(c))] = faces.orientation[c / 3];
    const std::vector<glm::dvec3> sum = groupTangentSums(mesh, faces, groups);
    const std::vector<std::uint32_t> rootOf = splitVerticesByGroup(mesh, groups);
    const std::size_t total = mesh.vertexCount();
    mesh.tangents.assign(total, glm::vec4(1, 0, 0, 1));
    mesh.bitangents.assign(total, glm::vec3(0, 1, 0));
    for (std::size_t v = 0; v < total; ++v) {
        const glm::dvec3 n = glm::normalize(glm::dvec3(mesh.normals[v]));
        if (rootOf[v] == UINT32_MAX) {  // unreferenced vertex
            const glm::dvec3 t = fallbackTangent(n);
            mesh.tangents[v] = glm::vec4(glm::vec3(t), 1.0f);
            mesh.bitangents[v] = glm::vec3(glm::cross(n, t));
            continue;
        }
        const int w = groupOrientation[rootOf[v]] < 0 ? -1 : 1;
        glm::dvec3 t = project(sum[rootOf[v]], n);
        const double len = glm::length(t);
        t = len > 1e-12 && std::isfinite(len) ? t / len : fallbackTangent(n);
        mesh.tangents[v] = glm::vec4(glm::vec3(t), static_cast<float>(w));
        mesh.bitangents[v] = glm::vec3(static_cast<double>(w) * glm::cross(n, t));
    }
}

}  // namespace nm
