#include "render/camera.h"

#include <algorithm>
#include <cmath>

#include <glm/gtc/matrix_transform.hpp>

namespace nm::render {

Camera Camera::framing(const Bounds& bounds, float aspect, float yawDeg, float pitchDeg) {
    return framingSphere(bounds.center(), bounds.radius(), aspect, yawDeg, pitchDeg);
}

Camera Camera::framing(const Mesh& mesh, float aspect, float yawDeg, float pitchDeg) {
    const glm::vec3 center = mesh.bounds().center();
    float radius2 = 0.0f;
    for (const glm::vec3& p : mesh.positions) radius2 = std::max(radius2, glm::dot(p - center, p - center));
    return framingSphere(center, std::sqrt(radius2), aspect, yawDeg, pitchDeg);
}

Camera Camera::framingSphere(const glm::vec3& center, float sphereRadius, float aspect, float yawDeg, float pitchDeg) {
    Camera c;
    c.yawDeg = yawDeg;
    c.pitchDeg = std::clamp(pitchDeg, -89.0f, 89.0f);
    c.target = center;
    // Only a mesh without extent (one point) needs a stand-in radius; an absolute floor would shrink
    // objects smaller than itself (a 1e-6 model framed as if it were 1e-5 across).
    const float radius = sphereRadius > 0.0f && std::isfinite(sphereRadius) ? sphereRadius : 1.0f;
    const float halfFovY = glm::radians(c.fovYDeg) * 0.5f;
    const float halfFovX = std::atan(std::tan(halfFovY) * aspect);
    // Small margin so silhouettes never touch the border.
    c.distance = 1.05f * radius / std::sin(std::min(halfFovY, halfFovX));
    c.nearPlane = std::max(c.distance - 1.5f * radius, c.distance * 0.01f);
    c.farPlane = c.distance + 1.5f * radius;
    return c;
}

Camera Camera::fit(const Mesh& mesh, float aspect, float yawDeg, float pitchDeg) {
    Camera c = framing(mesh, aspect, yawDeg, pitchDeg);
    const glm::vec3 toCamera = glm::normalize(c.position() - c.target);
    const glm::vec3 right = glm::normalize(glm::cross(glm::vec3(0, 1, 0), toCamera));
    const glm::vec3 up = glm::cross(toCamera, right);
    // Centre the silhouette's extent (parallel projection is close enough for centring).
    glm::vec2 lo(1e30f), hi(-1e30f);
    for (const glm::vec3& p : mesh.positions) {
        const glm::vec2 q(glm::dot(p - c.target, right), glm::dot(p - c.target, up));
        lo = glm::min(lo, q);
        hi = glm::max(hi, q);
    }
    const glm::vec2 mid = 0.5f * (lo + hi);
    c.target += mid.x * right + mid.y * up;
    const float tanY = std::tan(glm::radians(c.fovYDeg) * 0.5f), tanX = tanY * aspect;
    float distance = 0.0f;
    for (const glm::vec3& p : mesh.positions) {
        const glm::vec3 d = p - c.target;
        const float depth = glm::dot(d, toCamera);  // towards the camera
        distance = std::max({distance, depth + std::abs(glm::dot(d, right)) / tanX,
                             depth + std::abs(glm::dot(d, up)) / tanY});
    }
    const float radius = c.farPlane - c.distance;  // 1.5 x the bounding sphere radius
    if (distance > 0.0f && std::isfinite(distance)) c.distance = distance * 1.08f;  // else keep the sphere's
    c.nearPlane = std::max(c.distance - radius, c.distance * 0.01f);
    c.farPlane = c.distance + radius;
    return c;
}

glm::vec3 Camera::position() const {
    const float yaw = glm::radians(yawDeg), pitch = glm::radians(pitchDeg);
    const glm::vec3 dir(std::sin(yaw) * std::cos(pitch), std::sin(pitch), std::cos(yaw) * std::cos(pitch));
    return target + distance * dir;
}

glm::mat4 Camera::view() const { return glm::lookAt(position(), target, glm::vec3(0, 1, 0)); }

glm::mat4 Camera::projection(float aspect) const {
    return glm::perspective(glm::radians(fovYDeg), aspect, nearPlane, farPlane);
}

void Camera::orbit(float deltaYawDeg, float deltaPitchDeg) {
    yawDeg = std::fmod(yawDeg + deltaYawDeg, 360.0f);
    pitchDeg = std::clamp(pitchDeg + deltaPitchDeg, -89.0f, 89.0f);
}

}  // namespace nm::render
