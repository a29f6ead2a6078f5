#pragma once
// An orbit camera: looks at a target from `distance`, rotated by yaw (about +Y) and pitch.
// yaw = pitch = 0 looks down -Z from the +Z side with +Y up.
#include <glm/glm.hpp>

#include "core/mesh.h"

namespace nm::render {

struct Camera {
    glm::vec3 target{0.0f};
    float distance = 1.0f;
    float yawDeg = 0.0f;
    float pitchDeg = 0.0f;
    float fovYDeg = 35.0f;
    float nearPlane = 0.01f;
    float farPlane = 100.0f;

    // Frames the bounding sphere of `bounds` so it fits the narrower field of view at any yaw/pitch.
    static Camera framing(const Bounds& bounds, float aspect, float yawDeg = 0.0f, float pitchDeg = 0.0f);
    // Same, with the tighter sphere around the box centre that just holds every vertex.
    static Camera framing(const Mesh& mesh, float aspect, float yawDeg = 0.0f, float pitchDeg = 0.0f);

    // Frames the mesh tightly as seen from this yaw/pitch (the default for still images); orbiting
    // away from that view may then cut the silhouette, which framing() never does.
    static Camera fit(const Mesh& mesh, float aspect, float yawDeg, float pitchDeg);
    static Camera framingSphere(const glm::vec3& center, float radius, float aspect, float yawDeg, float pitchDeg);

    glm::vec3 position() const;
    glm::mat4 view() const;
    glm::mat4 projection(float aspect) const;
    // Adds to yaw/pitch; pitch stays within +-89 degrees so "up" stays defined.
    void orbit(float deltaYawDeg, float deltaPitchDeg);
};

}  // namespace nm::render
