#include "bake/ray_scene.h"

#include <algorithm>
#include <cstring>
#include <string>

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <pmmintrin.h>
#include <tbb/task_arena.h>
#include <xmmintrin.h>

#include "core/error.h"

namespace nm::bake {

FlushToZeroScope::FlushToZeroScope() : savedControl_(_mm_getcsr()) {
    _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
    _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

FlushToZeroScope::~FlushToZeroScope() { _mm_setcsr(savedControl_); }

namespace {

void onEmbreeError(void* user, RTCError code, const char* message) {
    auto* last = static_cast<std::string*>(user);
    *last = fmt::format("Embree error {}: {}", static_cast<int>(code), message ? message : "");
}

}  // namespace

RayScene::RayScene(const Mesh& mesh) : mesh_(mesh) {
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw Error(fmt::format("cannot start Embree (error {})", static_cast<int>(rtcGetDeviceError(nullptr))));
    rtcSetDeviceErrorFunction(device_, onEmbreeError, &lastError_);

    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
    // Robust mode: rays through shared edges and vertices do not slip between triangles.
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), mesh.vertexCount()));
    auto* indices = static_cast<std::uint32_t*>(rtcSetNewGeometryBuffer(
        geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(std::uint32_t), mesh.triangleCount()));
    if (!vertices || !indices) {
        rtcReleaseGeometry(geometry);
        release();
        throw Error("cannot allocate the ray-tracing scene: " + lastError_);
    }
    std::memcpy(vertices, mesh.positions.data(), mesh.vertexCount() * sizeof(glm::vec3));
    std::memcpy(indices, mesh.indices.data(), mesh.indices.size() * sizeof(std::uint32_t));
    rtcSetGeometryMask(geometry, 0xFFFFFFFFu);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    // One thread: the BVH (and so every tie between equidistant triangles) is the same for any thread count.
    tbb::task_arena single(1);
    single.execute([&] { rtcCommitScene(scene_); });
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE || !lastError_.empty()) {
        const std::string message = lastError_;
        release();
        throw Error("cannot build the ray-tracing scene: " + message);
    }
    const Bounds b = mesh.bounds();
    extent_ = std::max({b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z, 1e-30f});
}

RayScene::~RayScene() { release(); }

void RayScene::release() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
    scene_ = nullptr;
    device_ = nullptr;
}

}  // namespace nm::bake
