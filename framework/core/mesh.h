#pragma once
// The one mesh model: indexed triangles with per-vertex attributes in separate arrays.
// An attribute array is either empty (absent) or has one entry per vertex.
#include <cstdint>
#include <string>
#include <vector>

#include <glm/glm.hpp>

namespace nm {

struct Bounds {
    glm::vec3 min{0.0f};
    glm::vec3 max{0.0f};
    glm::vec3 center() const { return 0.5f * (min + max); }
    float radius() const { return 0.5f * glm::length(max - min); }
};

// Which convention a mesh's tangent frames follow (see geometry/tangent_convention.h).
enum class TangentConvention { Nmkit, MikkTSpace };

struct Mesh {
    std::vector<glm::vec3> positions;
    std::vector<glm::vec3> normals;
    std::vector<glm::vec2> uvs;
    // Tangent frame: tangent.xyz with handedness in tangent.w (+1 or -1), and the bitangent
    // stored explicitly because the extended OBJ format carries it.
    std::vector<glm::vec4> tangents;
    std::vector<glm::vec3> bitangents;
    std::vector<std::uint32_t> indices;  // three per triangle
    // What made tangents/bitangents, so a map baked against them is decoded the same way; set by the
    // frame builders and by the readers of files that say it (glTF, nmkit's OBJ comment).
    TangentConvention tangentConvention = TangentConvention::Nmkit;

    std::size_t vertexCount() const { return positions.size(); }
    std::size_t triangleCount() const { return indices.size() / 3; }
    bool hasNormals() const { return !normals.empty(); }
    bool hasUvs() const { return !uvs.empty(); }
    bool hasTangentFrames() const { return !tangents.empty() && !bitangents.empty(); }

    Bounds bounds() const;
};

// Throws nm::Error naming `source` when the mesh is empty, an attribute array has the wrong
// length, an index is out of range, or a value is NaN or infinite.
void validate(const Mesh& mesh, const std::string& source);

}  // namespace nm
