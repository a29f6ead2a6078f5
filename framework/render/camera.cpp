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
    const float radius = std::max(sphereRadius, 1e-6f);
    const float halfFovY = glm::radians(c.fovYDeg) * 0.5f;
    const float halfFovX = std::atan(std::tan(halfFovY) * aspect);
    // Small margin so silhouettes never touch the border.
    c.distance = 1.05f * radius / std::sin(std::min(halfFovY, halfFovX));
    c.nearPlane = std::max(c.distance - 1.5f * radius, c.distance * 0.01f);
    c.farPlane = c.distance + 1.5f * radius;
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
