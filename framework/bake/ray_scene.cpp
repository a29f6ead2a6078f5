#include "bake/ray_scene.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>

#include <embree3/rtcore.h>
#include <tbb/task_arena.h>
#include <fmt/format.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include "bake/embree_ray.h"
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

// The closest-hit rule for a BVH built on every thread, whatever order it meets triangles in: of hits at the
// same distance the lowest triangle index wins. Embree calls this for each hit no further than the best so
// far (tfar holds the candidate's distance); the context records each lane's best. A BVH built on one thread
// needs no rule (its layout, and so every tie, is fixed): the filter costs ~15 % of the bunny's ray time.
struct TieBreakContext {
    RTCIntersectContext context;  // first: Embree passes this address back
    float t[16];
    unsigned triangle[16];

    explicit TieBreakContext(bool decideTies) {
        rtcInitIntersectContext(&context);
        context.filter = decideTies ? lowestTriangleOnTies : nullptr;
        reset();
    }
    void reset() {
        std::fill(std::begin(t), std::end(t), std::numeric_limits<float>::infinity());
        std::fill(std::begin(triangle), std::end(triangle), ~0u);
    }
    static void lowestTriangleOnTies(const RTCFilterFunctionNArguments* args) {
        auto* self = reinterpret_cast<TieBreakContext*>(args->context);
        for (unsigned i = 0; i < args->N; ++i) {
            if (args->valid[i] != -1) continue;
            const unsigned lane = RTCRayN_id(args->ray, args->N, i) & 15u;
            const float t = RTCRayN_tfar(args->ray, args->N, i);
            const unsigned triangle = RTCHitN_primID(args->hit, args->N, i);
            if (t < self->t[lane] || (t == self->t[lane] && triangle < self->triangle[lane])) {
                self->t[lane] = t;
                self->triangle[lane] = triangle;
            } else {
                args->valid[i] = 0;
            }
        }
    }
};

static_assert(sizeof(RayPacketMemory) >= sizeof(RTCRayHit16) && alignof(RayPacketMemory) >= alignof(RTCRayHit16));

// rtcIntersect4/8/16 and the matching packet type for a width.
template <int W> struct Packet;
template <> struct Packet<4> {
    using Type = RTCRayHit4;
    static void trace(const int* valid, RTCScene s, RTCIntersectContext* c, Type* p) { rtcIntersect4(valid, s, c, p); }
};
template <> struct Packet<8> {
    using Type = RTCRayHit8;
    static void trace(const int* valid, RTCScene s, RTCIntersectContext* c, Type* p) { rtcIntersect8(valid, s, c, p); }
};
template <> struct Packet<16> {
    using Type = RTCRayHit16;
    static void trace(const int* valid, RTCScene s, RTCIntersectContext* c, Type* p) { rtcIntersect16(valid, s, c, p); }
};

template <int W>
void intersectPackets(RTCScene scene, bool decideTies, const RayQuery* queries, std::size_t count, RayAnswer* answers,
                      RayPacketMemory& memory) {
    TieBreakContext ties(decideTies);
    // Not COHERENT: Embree 3.13's coherent packet traversal let rays slip through a closed mesh
    // (BakeSphere test); the incoherent path finds every hit single rays find.
    ties.context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
    auto& packet = *reinterpret_cast<typename Packet<W>::Type*>(memory.bytes.data());
    alignas(64) int valid[W];
    for (std::size_t first = 0; first < count; first += W) {
        const std::size_t n = std::min<std::size_t>(W, count - first);
        for (std::size_t j = 0; j < W; ++j) {
            const bool active = j < n && queries[first + j].tfar >= 0.0f &&
                                embreeCanTrace(queries[first + j].origin, queries[first + j].direction);
            // An inactive lane is still a well-formed empty ray (tnear 0 > tfar -inf, mask 0): Embree's
            // fallback for packets wider than the CPU's ignores the valid mask and reads every lane.
            static const RayQuery none{glm::vec3(0.0f), glm::vec3(0.0f, 0.0f, 1.0f), -std::numeric_limits<float>::infinity()};
            const RayQuery& q = active ? queries[first + j] : none;
            valid[j] = active ? -1 : 0;
            packet.ray.org_x[j] = q.origin.x;
            packet.ray.org_y[j] = q.origin.y;
            packet.ray.org_z[j] = q.origin.z;
            packet.ray.dir_x[j] = q.direction.x;
            packet.ray.dir_y[j] = q.direction.y;
            packet.ray.dir_z[j] = q.direction.z;
            packet.ray.tnear[j] = 0.0f;
            packet.ray.tfar[j] = q.tfar;
            packet.ray.time[j] = 0.0f;
            packet.ray.mask[j] = active ? 0xFFFFFFFFu : 0u;
            packet.ray.id[j] = static_cast<unsigned>(j);
            packet.ray.flags[j] = 0;
            packet.hit.geomID[j] = RTC_INVALID_GEOMETRY_ID;
        }
        if (decideTies) ties.reset();
        Packet<W>::trace(valid, scene, &ties.context, &packet);
        for (std::size_t j = 0; j < n; ++j) {
            RayAnswer& a = answers[first + j];
            if (valid[j] && packet.hit.geomID[j] != RTC_INVALID_GEOMETRY_ID)
                a = {packet.ray.tfar[j], packet.hit.primID[j], packet.hit.u[j], packet.hit.v[j]};
            else
                a = RayAnswer{};
        }
    }
}

int nativePacketWidth(RTCDevice device) {
    if (rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY16_SUPPORTED)) return 16;
    if (rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY8_SUPPORTED)) return 8;
    if (rtcGetDeviceProperty(device, RTC_DEVICE_PROPERTY_NATIVE_RAY4_SUPPORTED)) return 4;
    return 1;
}

}  // namespace

// From here on a mesh is "large": its BVH is compact and built on every thread, with the tie rule.
constexpr std::size_t kLargeFromTriangles = 1000000;

bool embreeCanTrace(const glm::vec3& origin, const glm::vec3& direction) {
    constexpr float kLarge = 1.8e18f;  // Embree's FLT_LARGE is 1.844e18
    const glm::vec3 o = glm::abs(origin), d = glm::abs(direction);
    return o.x <= kLarge && o.y <= kLarge && o.z <= kLarge && d.x <= kLarge && d.y <= kLarge && d.z <= kLarge;
}

std::string embreeDeviceConfig() {
    const char* config = std::getenv("NMKIT_EMBREE_CONFIG");
    return config ? config : "";
}

RayScene::RayScene(const Mesh& mesh, Layout layout) : mesh_(mesh) {
    const std::string config = embreeDeviceConfig();
    device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
    if (!device_) {
        const RTCError code = rtcGetDeviceError(nullptr);  // reading it clears it: once
        throw Error(fmt::format("cannot start Embree with NMKIT_EMBREE_CONFIG \"{}\" (error {}{})", config,
                                static_cast<int>(code), code == RTC_ERROR_UNSUPPORTED_CPU ? ": this CPU lacks that ISA" : ""));
    }
    rtcSetDeviceErrorFunction(device_, onEmbreeError, &lastError_);
    packetWidth_ = nativePacketWidth(device_);

    scene_ = rtcNewScene(device_);
    rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_MEDIUM);
    // Robust mode: rays through shared edges and vertices do not slip between triangles. From a million
    // triangles the compact BVH (leaves index the vertices: the 10.5M-triangle ring's bake peaks at 0.82 GB
    // instead of 1.46 for the same CPU time; on the bunny its rays cost ~10 % more).
    const bool large = layout == Layout::Large || (layout == Layout::BySize && mesh.triangleCount() >= kLargeFromTriangles);
    tieRule_ = large || layout == Layout::Parallel;
    rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST | (large ? RTC_SCENE_FLAG_COMPACT : RTC_SCENE_FLAG_NONE) |
                                 (tieRule_ ? RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION : RTC_SCENE_FLAG_NONE));
    RTCGeometry geometry = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* vertices = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                                 3 * sizeof(float), mesh.vertexCount()));
    // The indices are the mesh's own (it outlives the scene): 12 bytes a triangle not copied. The vertices
    // are copied, since Embree reads 4 bytes past the last one.
    rtcSetSharedGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, mesh.indices.data(), 0,
                               3 * sizeof(std::uint32_t), mesh.triangleCount());
    if (!vertices || !lastError_.empty()) {
        rtcReleaseGeometry(geometry);
        release();
        throw Error("cannot allocate the ray-tracing scene: " + lastError_);
    }
    std::memcpy(vertices, mesh.positions.data(), mesh.vertexCount() * sizeof(glm::vec3));
    rtcSetGeometryMask(geometry, 0xFFFFFFFFu);
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene_, geometry);
    rtcReleaseGeometry(geometry);
    if (tieRule_) {
        rtcCommitScene(scene_);  // on every thread of the caller's arena
    } else {
        // One thread: the BVH, and so which of two equidistant triangles a ray reports, is the same for
        // any thread count.
        tbb::task_arena single(1);
        single.execute([&] { rtcCommitScene(scene_); });
    }
    if (rtcGetDeviceError(device_) != RTC_ERROR_NONE || !lastError_.empty()) {
        const std::string message = lastError_;
        release();
        throw Error("cannot build the ray-tracing scene: " + message);
    }
    const Bounds b = mesh.bounds();
    extent_ = std::max({b.max.x - b.min.x, b.max.y - b.min.y, b.max.z - b.min.z, 1e-30f});
}

RayScene::~RayScene() { release(); }

bool RayScene::intersect(const glm::vec3& origin, const glm::vec3& direction, float tnear, float tfar, Hit* hit) const {
    if (!embreeCanTrace(origin, direction) || !(tnear >= 0.0f) || !(tnear <= tfar)) return false;
    TieBreakContext ties(tieRule_);
    RTCRayHit rh{};
    setRayHit(rh, origin, direction, tnear, tfar);
    rtcIntersect1(scene_, &ties.context, &rh);
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
    hit->t = rh.ray.tfar;
    hit->triangle = rh.hit.primID;
    hit->barycentrics = glm::vec3(1.0f - rh.hit.u - rh.hit.v, rh.hit.u, rh.hit.v);
    return true;
}

void RayScene::intersect(const RayQuery* queries, std::size_t count, RayAnswer* answers, RayPacketMemory& memory,
                         int width) const {
    switch (width == 0 ? packetWidth_ : width) {
    case 16: return intersectPackets<16>(scene_, tieRule_, queries, count, answers, memory);
    case 8: return intersectPackets<8>(scene_, tieRule_, queries, count, answers, memory);
    case 4: return intersectPackets<4>(scene_, tieRule_, queries, count, answers, memory);
    default:
        for (std::size_t i = 0; i < count; ++i) {
            Hit hit;
            const RayQuery& q = queries[i];
            answers[i] = q.tfar >= 0.0f && intersect(q.origin, q.direction, 0.0f, q.tfar, &hit)
                             ? RayAnswer{hit.t, hit.triangle, hit.barycentrics.y, hit.barycentrics.z}
                             : RayAnswer{};
        }
    }
}

void RayScene::release() {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
    scene_ = nullptr;
    device_ = nullptr;
}

}  // namespace nm::bake
