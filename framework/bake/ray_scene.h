#pragma once
// The high-poly mesh as an Embree 3 scene. Embree types stay inside ray_scene.cpp and the baker.
#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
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

// One ray of a batch: from `origin` along `direction` over [0, tfar]. tfar < 0 (or NaN) means no ray.
struct RayQuery {
    glm::vec3 origin{0.0f}, direction{0.0f};
    float tfar = -1.0f;
};

// The closest hit of a RayQuery; t is infinite on a miss (and for no ray).
struct RayAnswer {
    float t = std::numeric_limits<float>::infinity();
    std::uint32_t triangle = 0;
    float u = 0.0f, v = 0.0f;
};

// Memory for one ray packet of the widest kind (16 lanes), 64-byte aligned as Embree asks. The caller owns
// it so that a thread reuses one, and a test can poison it before a batch.
struct alignas(64) RayPacketMemory {
    std::array<std::byte, 1280> bytes;
};

// Whether Embree's kernels take this ray: origin and direction inside +-1.8e18 and not NaN (they assert
// it; RayScene's calls treat any other ray as a miss).
bool embreeCanTrace(const glm::vec3& origin, const glm::vec3& direction);

// Embree's device configuration (rtcNewDevice): NMKIT_EMBREE_CONFIG when set, e.g. "isa=sse4.2" to run
// the SSE4.2 kernels on an AVX2 CPU or "verbose=2" to print the kernels chosen; else Embree's defaults.
std::string embreeDeviceConfig();

class RayScene {
public:
    // What a ray reports never depends on the thread count: either the BVH is built on one thread (a fixed
    // layout decides ties: Small), or on every thread and of hits at one distance the lowest triangle index
    // wins (an Embree filter that costs closest-hit rays ~15 %): Parallel, and Large, which also takes
    // Embree's compact layout (leaves index the vertices). BySize: Large from a million triangles, else
    // Small. Parallel suits bakes whose any-hit hemisphere rays (no ties) outnumber the closest-hit ones.
    // Throws nm::Error when Embree fails.
    enum class Layout { BySize, Small, Parallel, Large };
    explicit RayScene(const Mesh& mesh, Layout layout = Layout::BySize);
    ~RayScene();
    RayScene(const RayScene&) = delete;
    RayScene& operator=(const RayScene&) = delete;

    RTCSceneTy* scene() const { return scene_; }

    struct Hit {
        float t = 0.0f;
        std::uint32_t triangle = 0;
        glm::vec3 barycentrics{0.0f};
    };
    // The closest hit of one ray in [tnear, tfar]; false on a miss. A ray Embree cannot trace (a coordinate
    // NaN or beyond 1.8e18, tnear < 0 or > tfar) misses, in batches too.
    bool intersect(const glm::vec3& origin, const glm::vec3& direction, float tnear, float tfar, Hit* hit) const;
    // Closest hits for `count` rays, traced in packets of `width` lanes (0: packetWidth()). Lanes without a
    // ray hold a ray Embree can read safely: its fallback for packets wider than the CPU's reads them.
    void intersect(const RayQuery* queries, std::size_t count, RayAnswer* answers, RayPacketMemory& memory,
                   int width = 0) const;
    // The packet width this CPU's Embree kernels trace natively (16 with AVX-512, 8 with AVX/AVX2, 4 with
    // SSE), or 1 when the library has no packet kernels.
    int packetWidth() const { return packetWidth_; }
    const Mesh& mesh() const { return mesh_; }
    // Scene size, for self-intersection offsets.
    float extent() const { return extent_; }

private:
    void release();

    RTCDeviceTy* device_ = nullptr;
    RTCSceneTy* scene_ = nullptr;
    const Mesh& mesh_;
    float extent_ = 1.0f;
    int packetWidth_ = 1;
    bool tieRule_ = false;  // built on every thread, ties by triangle index
    std::string lastError_;
};

}  // namespace nm::bake
