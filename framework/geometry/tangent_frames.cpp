#include "geometry/tangent_frames.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <unordered_map>
#include <vector>

#include "core/bit_key.h"
#include "core/error.h"
#include "geometry/frame_math.h"

namespace nm {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr int kPositive = 0;  // side index of handedness +1
constexpr int kNegative = 1;  // side index of handedness -1
constexpr int kNoSide = -1;   // degenerate triangle: no handedness of its own

// Relative thresholds below which a triangle (sine of its angle in space or in uv) counts as flat.
constexpr double kFlatGeometry = 1e-10;
constexpr double kFlatUv = 1e-10;

using VertexKey = BitKey<8>;  // position, normal, uv

struct Accumulator {
    glm::dvec3 tangent{0.0};
    glm::dvec3 bitangent{0.0};
    bool used = false;
};

glm::dvec3 unitNormal(const glm::vec3& n) {
    const glm::dvec3 d(n);
    const double length = glm::length(d);
    return length > 0.0 && std::isfinite(length) ? d / length : glm::dvec3(0, 0, 1);
}

// v / |v|, scaled by its largest component first: the angle-weighted sums of a sliver's corner can be
// ~1e-160, whose squares underflow into denormals and give a "unit" vector of length 0.9998.
bool normalised(glm::dvec3 v, glm::dvec3& out) {
    const double largest = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    if (!(largest > 0.0) || !std::isfinite(largest)) return false;
    v /= largest;
    out = v / glm::length(v);
    return true;
}

// Removes the normal's component; false when too little is left to give a direction.
bool orthogonalise(const glm::dvec3& v, const glm::dvec3& n, glm::dvec3& out) {
    glm::dvec3 u;
    if (!normalised(v, u)) return false;
    const glm::dvec3 t = u - n * glm::dot(n, u);
    if (!(glm::length(t) > 1e-6)) return false;
    return normalised(t, out);
}

double cornerAngle(const glm::dvec3& a, const glm::dvec3& b) {
    return std::atan2(glm::length(glm::cross(a, b)), glm::dot(a, b));
}

}  // namespace

void computeTangentFrames(Mesh& mesh) {
    if (!mesh.hasNormals())
        throw Error("computeTangentFrames: the mesh has no normals (compute them first with computeSmoothNormals)");
    if (!mesh.hasUvs())
        throw Error("computeTangentFrames: the mesh has no uvs; tangent frames follow the uv directions");
    mesh.tangents.clear();
    mesh.bitangents.clear();
    mesh.tangentConvention = TangentConvention::Nmkit;
    validate(mesh, "computeTangentFrames");
    const std::size_t vertexCount = mesh.vertexCount();

    // Vertices with identical position, normal and uv accumulate one frame.
    std::unordered_map<VertexKey, std::uint32_t, BitKeyHash> groups;
    groups.reserve(vertexCount);
    std::vector<std::uint32_t> groupOf(vertexCount);
    for (std::size_t v = 0; v < vertexCount; ++v) {
        VertexKey key;
        const glm::vec3 p = mesh.positions[v] + glm::vec3(0.0f);  // -0 and +0 alike
        const glm::vec3 n = mesh.normals[v] + glm::vec3(0.0f);
        const glm::vec2 uv = mesh.uvs[v] + glm::vec2(0.0f);
        key.set(0, &p.x, 3);
        key.set(3, &n.x, 3);
        key.set(6, &uv.x, 2);
        groupOf[v] = groups.try_emplace(key, static_cast<std::uint32_t>(groups.size())).first->second;
    }

    std::vector<Accumulator> sums(2 * groups.size());
    std::vector<signed char> cornerSide(mesh.indices.size(), kNoSide);
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* tri = &mesh.indices[3 * t];
        const glm::dvec3 p[3] = {glm::dvec3(mesh.positions[tri[0]]), glm::dvec3(mesh.positions[tri[1]]),
                                 glm::dvec3(mesh.positions[tri[2]])};
        const glm::dvec2 uv[3] = {glm::dvec2(mesh.uvs[tri[0]]), glm::dvec2(mesh.uvs[tri[1]]),
                                  glm::dvec2(mesh.uvs[tri[2]])};
        const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
        const glm::dvec2 d1 = uv[1] - uv[0], d2 = uv[2] - uv[0];
        const glm::dvec3 faceNormal = glm::cross(e1, e2);
        const double uvArea2 = d1.x * d2.y - d2.x * d1.y;
        if (!(glm::length(faceNormal) > kFlatGeometry * glm::length(e1) * glm::length(e2))) continue;
        if (!(std::fabs(uvArea2) > kFlatUv * glm::length(d1) * glm::length(d2))) continue;

        // Lengyel's dP/du and dP/dv times the uv area; only their directions are used.
        const double uvSign = uvArea2 > 0.0 ? 1.0 : -1.0;
        glm::dvec3 tangent = (e1 * d2.y - e2 * d1.y) * uvSign;
        glm::dvec3 bitangent = (e2 * d1.x - e1 * d2.x) * uvSign;
        const double tl = glm::length(tangent), bl = glm::length(bitangent);
        if (!(tl > 0.0) || !(bl > 0.0) || !std::isfinite(tl) || !std::isfinite(bl)) continue;
        tangent /= tl;
        bitangent /= bl;

        for (int c = 0; c < 3; ++c) {
            const std::uint32_t v = tri[c];
            // Handedness as seen from the vertex normal, so flipped winding does not flip it.
            const double facing = glm::dot(glm::dvec3(mesh.normals[v]), faceNormal) < 0.0 ? -1.0 : 1.0;
            const int side = uvSign * facing > 0.0 ? kPositive : kNegative;
            const double weight = cornerAngle(p[(c + 1) % 3] - p[c], p[(c + 2) % 3] - p[c]);
            Accumulator& sum = sums[2 * groupOf[v] + side];
            sum.tangent += weight * tangent;
            sum.bitangent += weight * bitangent;
            sum.used = true;
            cornerSide[3 * t + c] = static_cast<signed char>(side);
        }
    }

    // Each vertex keeps its index for the side of its first triangle; the other side gets a copy.
    std::vector<signed char> vertexSide(vertexCount, kNoSide);
    std::vector<std::uint32_t> mirrorCopy(vertexCount, kNone);
    std::vector<std::uint32_t> copySource;
    for (std::size_t i = 0; i < mesh.indices.size(); ++i) {
        const int side = cornerSide[i];
        if (side == kNoSide) continue;
        const std::uint32_t v = mesh.indices[i];
        if (vertexSide[v] == kNoSide) vertexSide[v] = static_cast<signed char>(side);
        if (vertexSide[v] == side) continue;
        if (mirrorCopy[v] == kNone) {
            mirrorCopy[v] = static_cast<std::uint32_t>(vertexCount + copySource.size());
            copySource.push_back(v);
        }
        mesh.indices[i] = mirrorCopy[v];
    }
    // Vertices only degenerate triangles use take whichever side their group has (+1 when none).
    for (std::size_t v = 0; v < vertexCount; ++v)
        if (vertexSide[v] == kNoSide)
            vertexSide[v] = sums[2 * groupOf[v] + kPositive].used || !sums[2 * groupOf[v] + kNegative].used
                                ? kPositive
                                : kNegative;

    const std::size_t total = vertexCount + copySource.size();
    mesh.positions.reserve(total);
    mesh.normals.reserve(total);
    mesh.uvs.reserve(total);
    for (std::uint32_t source : copySource) {
        mesh.positions.push_back(mesh.positions[source]);
        mesh.normals.push_back(mesh.normals[source]);
        mesh.uvs.push_back(mesh.uvs[source]);
    }

    mesh.tangents.resize(total);
    mesh.bitangents.resize(total);
    for (std::size_t v = 0; v < total; ++v) {
        const std::uint32_t source = v < vertexCount ? static_cast<std::uint32_t>(v) : copySource[v - vertexCount];
        const int side = v < vertexCount ? vertexSide[v] : 1 - vertexSide[source];
        const Accumulator& sum = sums[2 * groupOf[source] + side];
        const glm::dvec3 n = unitNormal(mesh.normals[source]);
        double w = side == kPositive ? 1.0 : -1.0;
        glm::dvec3 tangent;
        // The summed bitangent stands in when the summed tangent is (nearly) parallel to the normal.
        const bool framed = sum.used && (orthogonalise(sum.tangent, n, tangent) ||
                                         orthogonalise(w * glm::cross(sum.bitangent, n), n, tangent));
        if (!framed) {
            tangent = fallbackTangent(n);
            if (!sum.used) w = 1.0;
        }
        const glm::dvec3 bitangent = w * glm::cross(n, tangent);
        mesh.tangents[v] = glm::vec4(glm::vec3(tangent), static_cast<float>(w));
        mesh.bitangents[v] = glm::vec3(bitangent);
    }
}

}  // namespace nm
