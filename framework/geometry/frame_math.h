#pragma once
// Small pieces shared by the two tangent-frame builders.
#include <glm/glm.hpp>

namespace nm {

// A deterministic unit tangent for a vertex no triangle gives a frame: the coordinate axis least
// aligned with the unit normal n (first one on ties), orthogonalised against it.
inline glm::dvec3 fallbackTangent(const glm::dvec3& n) {
    const glm::dvec3 a = glm::abs(n);
    glm::dvec3 axis(0.0);
    if (a.x <= a.y && a.x <= a.z) axis.x = 1.0;
    else if (a.y <= a.z) axis.y = 1.0;
    else axis.z = 1.0;
    return glm::normalize(axis - n * glm::dot(n, axis));
}

}  // namespace nm
