#pragma once
// The high-poly mesh as an Embree 3 scene. Embree types stay inside ray_scene.cpp and the baker.
#include <cstdint>
#include <memory>
#include <string>

#include <glm/glm.hpp>

#include "core/mesh.h"

struct RTCDeviceTy;
struct RTCSceneTy;

namespace nm::bake {

// Flush-to-zero and denormals-are-zero on the calling thread while it lives (Embree asks for it on every
// tracing thread). The previous mode comes back afterwards: the caller's own thread often runs bake tiles
// too, and must not keep denormal flushing (it broke unit-length frames of tiny triangles after a bake).
class FlushToZeroScope {
public:
    FlushToZeroScope();
    ~FlushToZeroScope();
    FlushToZeroScope(const FlushToZeroScope&) = delete;
    FlushToZeroScope& operator=(const FlushToZeroScope&) = delete;

private:
    unsigned savedControl_;
};

class RayScene {
public:
    // Builds the BVH single-threaded, so its layout (and which of two equidistant triangles a ray
    // reports) does not depend on the thread count. Throws nm::Error when Embree fails.
    explicit RayScene(const Mesh& mesh);
    ~RayScene();
    RayScene(const RayScene&) = delete;
    RayScene& operator=(const RayScene&) = delete;

    RTCSceneTy* scene() const { return scene_; }
    const Mesh& mesh() const { return mesh_; }
    // Scene size, for self-intersection offsets.
    float extent() const { return extent_; }

private:
    void release();

    RTCDeviceTy* device_ = nullptr;
    RTCSceneTy* scene_ = nullptr;
    const Mesh& mesh_;
    float extent_ = 1.0f;
    std::string lastError_;
};

}  // namespace nm::bake
