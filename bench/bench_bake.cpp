// Baking speed: texels/s and rays/s of whole bakes (BVH build, uv raster, rays, dilation), and the bare
// Embree rate for the same rays (the limit). Run build/bin/bench_bake; the README of the issue quotes
// ATI NormalMapper 3.2 (bunny 1024^2 object space 4.4 s; 256^2 with 261 occlusion rays 80 s) and
// Blender 3.4 Cycles (1024^2 object space 1.05 s; 1024^2 occlusion at 64 samples 23.7 s, its bake call alone:
// bench/occlusion_vs_cycles.sh) on 2 cores.
#include <cstring>
#include <filesystem>
#include <map>
#include <vector>

#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "bake/baker.h"
#include "bake/calibrate.h"
#include "bake/ray_scene.h"
#include "bake/sampling.h"
#include "bake/uv_raster.h"
#include "geometry/normals.h"
#include "geometry/tangent_frames.h"
#include "io/mesh_io.h"

namespace {

struct Pair {
    nm::Mesh low, high;
    bool ok = false;
};

const Pair& meshes(const std::string& low, const std::string& high) {
    static std::map<std::string, Pair> cache;
    auto [it, fresh] = cache.try_emplace(low + "|" + high);
    if (fresh) {
        const std::filesystem::path root(NMKIT_SHARED_DATA);
        if (std::filesystem::exists(root / low) && std::filesystem::exists(root / high)) {
            it->second.low = nm::readMesh(root / low);
            it->second.high = nm::readMesh(root / high);
            if (!it->second.low.hasNormals()) nm::computeSmoothNormals(it->second.low);
            if (!it->second.high.hasNormals()) nm::computeSmoothNormals(it->second.high);
            nm::computeTangentFrames(it->second.low);
            it->second.ok = true;
        }
    }
    return it->second;
}

const char* kBumpLow = "ati/AddedBumpL.nmf";
const char* kBumpHigh = "ati/AddedBumpH.nmf";
const char* kBunnyLow = "models/bunny-low-4800.obj";
const char* kBunnyHigh = "models/stanford-bunny.obj";

void bakeCase(benchmark::State& state, const char* low, const char* high, int size, nm::bake::Space space, int samples,
              int occlusionRays) {
    const Pair& m = meshes(low, high);
    if (!m.ok) {
        state.SkipWithError("shared data not present");
        return;
    }
    nm::bake::BakeOptions s;
    s.width = s.height = size;
    s.space = space;
    s.samples = samples;
    s.occlusionRays = occlusionRays;
    nm::bake::Stats stats;
    double texels = 0, rays = 0, traceSeconds = 0;
    for (auto _ : state) {
        benchmark::DoNotOptimize(nm::bake::bake(m.low, m.high, s, &stats));
        texels += static_cast<double>(stats.coveredTexels);
        rays += static_cast<double>(stats.rays + stats.occlusionRays);
        traceSeconds += stats.traceSeconds;
    }
    // The ray stage alone (surface samples, rays, hit rules, hemisphere rays): against bareEmbree's rays/s.
    state.counters["trace rays/s"] = rays / traceSeconds;
    state.counters["texels/s"] = benchmark::Counter(texels, benchmark::Counter::kIsRate);
    state.counters["rays/s"] = benchmark::Counter(rays, benchmark::Counter::kIsRate);
    state.counters["rays"] = static_cast<double>(stats.rays + stats.occlusionRays);
}

// The baker's rays without the baker: centre samples of every covered texel, cast forwards, then
// backwards bounded by the front hit, in 16-ray packets; hemisphere rays from the chosen hits as streams.
// All cores, like the baker.
struct BareRays {
    std::vector<glm::vec3> origin, direction;
    std::vector<glm::ivec2> texel;
};

BareRays normalRays(const nm::Mesh& low, int size) {
    const nm::bake::UvRaster raster = nm::bake::rasterizeUvs(low, size, size);
    BareRays rays;
    for (const nm::bake::TexelOwner& o : raster.owners) {
        if (o.triangle < 0) continue;
        const std::uint32_t* i = &low.indices[3 * static_cast<std::size_t>(o.triangle)];
        const glm::vec3 b = o.barycentrics;
        rays.origin.push_back(b.x * low.positions[i[0]] + b.y * low.positions[i[1]] + b.z * low.positions[i[2]]);
        rays.direction.push_back(glm::normalize(b.x * low.normals[i[0]] + b.y * low.normals[i[1]] + b.z * low.normals[i[2]]));
        const std::size_t k = static_cast<std::size_t>(&o - raster.owners.data());
        rays.texel.emplace_back(static_cast<int>(k % static_cast<std::size_t>(size)), static_cast<int>(k / static_cast<std::size_t>(size)));
    }
    return rays;
}

// Closest hits of every ray, in packets of this CPU's native width (the baker's batch call, nothing else).
// width 0: the native one; 16 on a CPU without AVX-512 is Embree's emulated (split) packet.
void traceAll(const nm::bake::RayScene& scene, const BareRays& rays, float sign, const std::vector<float>& tfar,
              std::vector<float>& t, std::vector<std::uint32_t>& prim, std::vector<glm::vec2>* uv = nullptr, int width = 0) {
    const std::size_t n = rays.origin.size();
    std::vector<nm::bake::RayQuery> queries(n);
    for (std::size_t k = 0; k < n; ++k)
        queries[k] = {rays.origin[k], sign * rays.direction[k], tfar.empty() ? INFINITY : tfar[k]};
    std::vector<nm::bake::RayAnswer> answers(n);
    constexpr std::size_t kBatch = 1024;
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, (n + kBatch - 1) / kBatch), [&](const tbb::blocked_range<std::size_t>& r) {
        const nm::bake::FlushToZeroScope flushToZero;
        nm::bake::RayPacketMemory memory;
        for (std::size_t b = r.begin(); b != r.end(); ++b) {
            const std::size_t first = b * kBatch;
            scene.intersect(queries.data() + first, std::min(kBatch, n - first), answers.data() + first, memory, width);
        }
    });
    t.resize(n);
    prim.resize(n);
    if (uv) uv->resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        t[k] = answers[k].t;
        prim[k] = answers[k].triangle;
        if (uv) (*uv)[k] = {answers[k].u, answers[k].v};
    }
}

// How bareEmbree casts hemisphere rays: streams of one texel's rays (incoherent or coherent flag), or
// packets of 16 or 8 rays.
enum class Hemisphere { Stream, CoherentStream, Packets16, Packets8 };

void bareEmbree(benchmark::State& state, const char* low, const char* high, int size, int occlusionRays,
                Hemisphere mode = Hemisphere::Stream, int width = 0) {
    const Pair& m = meshes(low, high);
    if (!m.ok) {
        state.SkipWithError("shared data not present");
        return;
    }
    const nm::bake::FlushToZeroScope flushToZero;
    const nm::bake::RayScene scene(m.high, occlusionRays > 0 ? nm::bake::RayScene::Layout::Parallel : nm::bake::RayScene::Layout::BySize);  // as the baker builds it
    const BareRays rays = normalRays(m.low, size);
    std::vector<float> tf, tb;
    std::vector<std::uint32_t> pf, pb;
    std::vector<glm::vec2> uf, ub;
    // Hemisphere rays from the chosen hit points, prepared outside the timing.
    std::vector<RTCRay> hemisphere;
    if (occlusionRays > 0) {
        traceAll(scene, rays, 1.0f, {}, tf, pf, &uf);
        traceAll(scene, rays, -1.0f, tf, tb, pb, &ub);
        // The baker's own hemisphere rays: from the closer hit (the closest rule), nudged off it along
        // its face normal, around its interpolated normal, the texel's rotation of the same point set.
        const nm::bake::HemispherePattern pattern(nm::bake::hammersley(occlusionRays));
        std::vector<float> lx(pattern.size()), ly(pattern.size()), lz(pattern.size());
        hemisphere.reserve(rays.origin.size() * pattern.size());
        const nm::Mesh& h = scene.mesh();
        for (std::size_t i = 0; i < rays.origin.size(); ++i) {
            const bool front = !(tb[i] < tf[i]);
            const float t = front ? tf[i] : tb[i];
            if (!(t < INFINITY)) continue;  // a miss: the baker starts from the surface point; left out here
            const std::uint32_t* tri = &h.indices[3 * static_cast<std::size_t>(front ? pf[i] : pb[i])];
            const glm::vec3 b(1.0f - (front ? uf[i] : ub[i]).x - (front ? uf[i] : ub[i]).y, (front ? uf[i] : ub[i]).x, (front ? uf[i] : ub[i]).y);
            const glm::vec3 p = rays.origin[i] + (front ? t : -t) * rays.direction[i];
            glm::vec3 geometric = glm::normalize(glm::cross(h.positions[tri[1]] - h.positions[tri[0]], h.positions[tri[2]] - h.positions[tri[0]]));
            const glm::vec3 n = glm::normalize(b.x * h.normals[tri[0]] + b.y * h.normals[tri[1]] + b.z * h.normals[tri[2]]);
            if (glm::dot(geometric, n) < 0.0f) geometric = -geometric;
            const float eps = 4e-6f * (std::max({std::abs(p.x), std::abs(p.y), std::abs(p.z)}) + t) + 1e-9f * scene.extent();
            const glm::vec3 o = p + eps * geometric;
            glm::vec3 tx, ty;
            nm::bake::orthonormalBasis(n, tx, ty);
            const auto [x, y] = rays.texel[i];
            pattern.locals(nm::bake::HemispherePattern::rotation(nm::bake::unitFloat(nm::bake::hashTexel(x, y, 0x243F6A88U)),
                                                                 nm::bake::unitFloat(nm::bake::hashTexel(x, y, 0x243F6A88U ^ 0x5bd1e995U))),
                           lx.data(), ly.data(), lz.data());
            for (std::size_t k = 0; k < pattern.size(); ++k) {
                const glm::vec3 d = lx[k] * tx + ly[k] * ty + lz[k] * n;
                RTCRay r{};
                r.org_x = o.x;
                r.org_y = o.y;
                r.org_z = o.z;
                r.dir_x = d.x;
                r.dir_y = d.y;
                r.dir_z = d.z;
                r.tnear = eps;
                r.tfar = INFINITY;
                r.mask = 0xFFFFFFFFu;
                hemisphere.push_back(r);
            }
        }
    }
    std::vector<RTCRay> work;
    double count = 0;
    for (auto _ : state) {
        if (occlusionRays == 0) {
            traceAll(scene, rays, 1.0f, {}, tf, pf, nullptr, width);
            traceAll(scene, rays, -1.0f, tf, tb, pb, nullptr, width);
            state.counters["lanes"] = width ? width : scene.packetWidth();
            count += 2.0 * static_cast<double>(rays.origin.size());
        } else {
            state.PauseTiming();
            work = hemisphere;
            state.ResumeTiming();
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            context.flags = mode == Hemisphere::CoherentStream ? RTC_INTERSECT_CONTEXT_FLAG_COHERENT : RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
            const std::size_t per = static_cast<std::size_t>(occlusionRays), texels = work.size() / per;
            state.counters["texels"] = static_cast<double>(texels);
            tbb::parallel_for(tbb::blocked_range<std::size_t>(0, texels, 64), [&](const tbb::blocked_range<std::size_t>& r) {
                const nm::bake::FlushToZeroScope flushToZero;
                RTCIntersectContext ctx = context;
                if (mode == Hemisphere::Stream || mode == Hemisphere::CoherentStream) {
                    // The same batching as the baker: one texel's rays per stream call.
                    for (std::size_t t = r.begin(); t != r.end(); ++t)
                        rtcOccluded1M(scene.scene(), &ctx, work.data() + t * per, static_cast<unsigned>(per), sizeof(RTCRay));
                    return;
                }
                RTCRay16 p;
                alignas(64) int valid[16];
                const std::size_t lanes = mode == Hemisphere::Packets8 ? 8 : 16;
                for (std::size_t t = r.begin(); t != r.end(); ++t)
                    for (std::size_t f = 0; f < per; f += lanes) {
                        for (std::size_t j = 0; j < lanes; ++j) {
                            valid[j] = f + j < per ? -1 : 0;
                            // An empty lane is still a well-formed ray: Embree's fallback for packets
                            // wider than the CPU's ignores the valid mask (see RayScene::intersect).
                            static const RTCRay empty{0, 0, 0, 0, 0, 0, 1, 0, -INFINITY, 0, 0, 0};
                            const RTCRay& q = valid[j] ? work[t * per + f + j] : empty;
                            p.org_x[j] = q.org_x; p.org_y[j] = q.org_y; p.org_z[j] = q.org_z;
                            p.dir_x[j] = q.dir_x; p.dir_y[j] = q.dir_y; p.dir_z[j] = q.dir_z;
                            p.tnear[j] = q.tnear; p.tfar[j] = q.tfar; p.mask[j] = q.mask; p.time[j] = 0; p.flags[j] = 0; p.id[j] = 0;
                        }
                        if (lanes == 16) {
                            rtcOccluded16(valid, scene.scene(), &ctx, &p);
                            continue;
                        }
                        RTCRay8 p8;
                        for (std::size_t j = 0; j < 8; ++j) {
                            p8.org_x[j] = p.org_x[j]; p8.org_y[j] = p.org_y[j]; p8.org_z[j] = p.org_z[j];
                            p8.dir_x[j] = p.dir_x[j]; p8.dir_y[j] = p.dir_y[j]; p8.dir_z[j] = p.dir_z[j];
                            p8.tnear[j] = p.tnear[j]; p8.tfar[j] = p.tfar[j]; p8.mask[j] = p.mask[j];
                            p8.time[j] = 0; p8.flags[j] = 0; p8.id[j] = 0;
                        }
                        rtcOccluded8(valid, scene.scene(), &ctx, &p8);
                    }
            });
            count += static_cast<double>(work.size());
        }
    }
    state.counters["rays/s"] = benchmark::Counter(count, benchmark::Counter::kIsRate);
}

using S = nm::bake::Space;

}  // namespace

// AddedBump 1024^2 as ATI's plain, -1 (5 samples), -5 (37 samples) and -o (261 occlusion rays) runs.
BENCHMARK_CAPTURE(bakeCase, addedbump_1024_plain, kBumpLow, kBumpHigh, 1024, S::Tangent, 1, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bakeCase, addedbump_1024_s5, kBumpLow, kBumpHigh, 1024, S::Tangent, 5, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bakeCase, addedbump_1024_s37, kBumpLow, kBumpHigh, 1024, S::Tangent, 37, 0)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bakeCase, addedbump_1024_ao261, kBumpLow, kBumpHigh, 1024, S::Tangent, 1, 261)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bareEmbree, addedbump_1024_normal_rays, kBumpLow, kBumpHigh, 1024, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
// The bunny: 4.8k-triangle low-poly onto the 69k scan.
BENCHMARK_CAPTURE(bakeCase, bunny_1024_object, kBunnyLow, kBunnyHigh, 1024, S::Object, 1, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bakeCase, bunny_1024_tangent, kBunnyLow, kBunnyHigh, 1024, S::Tangent, 1, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bakeCase, bunny_2048_object, kBunnyLow, kBunnyHigh, 2048, S::Object, 1, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bakeCase, bunny_2048_tangent, kBunnyLow, kBunnyHigh, 2048, S::Tangent, 1, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bareEmbree, bunny_1024_normal_rays, kBunnyLow, kBunnyHigh, 1024, 0)->Unit(benchmark::kMillisecond)->UseRealTime();
// The same rays always in 16-lane packets (before 2026-12: Embree splits them where the CPU has no AVX-512).
BENCHMARK_CAPTURE(bareEmbree, bunny_1024_normal_rays_16_lanes, kBunnyLow, kBunnyHigh, 1024, 0, Hemisphere::Stream, 16)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bareEmbree, bunny_1024_normal_rays_4_lanes, kBunnyLow, kBunnyHigh, 1024, 0, Hemisphere::Stream, 4)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bareEmbree, bunny_1024_normal_rays_single, kBunnyLow, kBunnyHigh, 1024, 0, Hemisphere::Stream, 1)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK_CAPTURE(bakeCase, bunny_256_object_ao261, kBunnyLow, kBunnyHigh, 256, S::Object, 1, 261)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bareEmbree, bunny_256_ao261_rays, kBunnyLow, kBunnyHigh, 256, 261)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bareEmbree, bunny_256_ao261_rays_coherent, kBunnyLow, kBunnyHigh, 256, 261, Hemisphere::CoherentStream)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bareEmbree, bunny_256_ao261_rays_packets8, kBunnyLow, kBunnyHigh, 256, 261, Hemisphere::Packets8)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bareEmbree, bunny_256_ao261_rays_packets16, kBunnyLow, kBunnyHigh, 256, 261, Hemisphere::Packets16)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bakeCase, bunny_1024_object_ao64, kBunnyLow, kBunnyHigh, 1024, S::Object, 1, 64)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bakeCase, bunny_1024_tangent_ao261, kBunnyLow, kBunnyHigh, 1024, S::Tangent, 1, 261)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(bakeCase, bunny_1024_tangent_ao581, kBunnyLow, kBunnyHigh, 1024, S::Tangent, 1, 581)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

// --target-error on a given low-poly (nmkit bake's path): the calibration alone, its high-poly BVH built
// before (the final bake reuses it). Counters: candidates measured and the chosen map size.
void calibrateCase(benchmark::State& state, const char* low, const char* high, double targetDegrees) {
    const Pair& m = meshes(low, high);
    if (!m.ok) {
        state.SkipWithError("shared data not present");
        return;
    }
    const nm::bake::PreparedHigh prepared(m.high);
    nm::bake::BakeOptions s;
    s.space = nm::bake::Space::Tangent;
    nm::bake::CalibrationOptions o;
    o.targetDegrees = targetDegrees;
    o.sizes = {128, 256, 512, 1024, 2048};
    const auto shared = std::shared_ptr<const nm::Mesh>(&m.low, [](const nm::Mesh*) {});
    nm::bake::Calibration c;
    for (auto _ : state) c = nm::bake::calibrate(prepared, [&](std::size_t, int) { return shared; }, s, o);
    state.counters["candidates"] = static_cast<double>(c.candidates.size());
    state.counters["size"] = c.chosen.size;
    state.counters["bound_deg"] = c.chosen.error.upperDegrees;
}
BENCHMARK_CAPTURE(calibrateCase, bunny_target_2deg, kBunnyLow, kBunnyHigh, 2.0)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);
BENCHMARK_CAPTURE(calibrateCase, bunny_target_1deg, kBunnyLow, kBunnyHigh, 1.0)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

BENCHMARK_MAIN();
