#include "bake/baker.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <cmath>
#include <mutex>

#include <embree3/rtcore.h>
#include <fmt/format.h>
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>
#include <tbb/task_group.h>

#include "bake/curvature.h"
#include "bake/dilate.h"
#include "bake/embree_ray.h"
#include "bake/ray_scene.h"
#include "bake/sampling.h"
#include "bake/uv_raster.h"
#include "core/error.h"
#include "geometry/normals.h"

namespace nm::bake {

namespace {

constexpr int kTile = 32;
constexpr float kInf = std::numeric_limits<float>::infinity();

glm::vec3 safeNormalize(const glm::vec3& v, const glm::vec3& fallback) {
    const float len2 = glm::dot(v, v);
    if (len2 > 1e-30f && std::isfinite(len2)) return v / std::sqrt(len2);
    return fallback;
}

// One surface sample on the low-poly mesh.
struct SurfaceSample {
    glm::vec3 position{0.0f}, normal{0.0f};
    glm::vec3 inwardOrigin{0.0f}, inwardDirection{0.0f};  // cage or extrusion rays
    glm::vec3 tangent{0.0f}, bitangent{0.0f};
    glm::vec3 frameNormal{0.0f};  // MikkTSpace: the unnormalised interpolated normal of the basis
    float sign = 1.0f;            // MikkTSpace: the handedness (sign of the interpolated w)
    bool valid = false;
};

// One chosen high-poly hit.
struct Hit {
    bool found = false;
    float t = 0.0f;             // signed distance along the low-poly normal from the surface point
    glm::vec3 position{0.0f};   // the hit point
    std::uint32_t triangle = 0;
    glm::vec3 barycentrics{0.0f};
    glm::vec3 normal{0.0f};     // interpolated high-poly normal (unit)
    glm::vec3 geometric{0.0f};  // high-poly face normal, on the side of `normal`
};

RayAnswer intersectOne(const RayScene& scene, const glm::vec3& origin, const glm::vec3& direction, float tnear, float tfar) {
    RayScene::Hit hit;
    if (!scene.intersect(origin, direction, tnear, tfar, &hit)) return {};
    return {hit.t, hit.triangle, hit.barycentrics.y, hit.barycentrics.z};
}

class TileBaker {
public:
    // Bakes the texels whose triangle is in `group` (all of them when triangleGroup is empty) against `high`;
    // hemisphere rays go against `occluders`.
    TileBaker(const Mesh& low, const RayScene& high, const std::vector<float>& highCurvature, const RayScene& occluders,
              const std::vector<std::uint32_t>& triangleGroup, std::uint32_t group, const BakeOptions& settings,
              const UvRaster& raster, Maps& maps)
        : low_(low), high_(high), highMesh_(high.mesh()), highCurvature_(highCurvature), occluders_(occluders), triangleGroup_(triangleGroup), group_(group),
          settings_(settings), raster_(raster), maps_(maps),
          pattern_(settings.sampleOffsets.empty() ? texelSamplePattern(settings.samples) : settings.sampleOffsets) {
        if (settings.occlusionRays > 0) occlusionPattern_ = HemispherePattern(hammersley(settings.occlusionRays));
        if (settings.bentRays > 0 && settings.bentRays != settings.occlusionRays) bentPattern_ = HemispherePattern(hammersley(settings.bentRays));
    }

    void bakeTile(int tx0, int ty0, int tx1, int ty1, Stats& stats) {
        texels_.clear();
        slots_.clear();
        for (int y = ty0; y < ty1; ++y)
            for (int x = tx0; x < tx1; ++x)
                if (mine(raster_.at(x, y).triangle)) {
                    texels_.emplace_back(x, y);
                    slots_.emplace_back(x, y);
                }
        bakeListed(stats);
    }

    // Texels first..last of `list`, written to pixels (first + k, 0) of the output.
    void bakeList(const std::vector<glm::ivec2>& list, std::size_t first, std::size_t last, Stats& stats) {
        texels_.clear();
        slots_.clear();
        for (std::size_t k = first; k < last; ++k)
            if (mine(raster_.at(list[k].x, list[k].y).triangle)) {
                texels_.emplace_back(list[k].x, list[k].y);
                slots_.emplace_back(static_cast<int>(k), 0);
            }
        bakeListed(stats);
    }

private:
    bool mine(int triangle) const {
        return triangle >= 0 && (triangleGroup_.empty() || triangleGroup_[static_cast<std::size_t>(triangle)] == group_);
    }

    void bakeListed(Stats& stats) {
        const FlushToZeroScope flushToZero;
        const std::size_t s = pattern_.size();
        if (texels_.empty()) return;

        samples_.assign(texels_.size() * s, SurfaceSample{});
        for (std::size_t i = 0; i < texels_.size(); ++i) {
            const auto [x, y] = texels_[i];
            const TexelOwner& owner = raster_.at(x, y);
            const std::uint32_t tri = static_cast<std::uint32_t>(owner.triangle);
            if (s == 1 && pattern_[0] == glm::vec2(0.0f)) {
                samples_[i] = surfaceSample(tri, owner.barycentrics);
                continue;
            }
            const UvTriangle uvTri = uvTriangle(low_, tri, raster_.width, raster_.height);
            for (std::size_t k = 0; k < s; ++k) {
                double distance = 0.0;
                const glm::dvec3 b = nearestBarycentrics(uvTri, glm::dvec2(x, y) + glm::dvec2(pattern_[k]), &distance);
                samples_[i * s + k] = surfaceSample(tri, glm::vec3(b));
            }
        }
        stats.samples += samples_.size();

        hits_.assign(samples_.size(), Hit{});
        if (settings_.rule == HitRule::Closest || inward())
            traceClosest(stats);
        else
            traceByRule(stats);

        if (everything_) countCrossGroup(stats);
        degenerateFrames_ = 0;
        for (std::size_t i = 0; i < texels_.size(); ++i) finishTexel(i, stats);
        stats.degenerateFrames += degenerateFrames_;
    }

    SurfaceSample surfaceSample(std::uint32_t tri, const glm::vec3& b) const {
        SurfaceSample out;
        const std::uint32_t* idx = &low_.indices[3 * tri];
        const glm::vec3 &p0 = low_.positions[idx[0]], &p1 = low_.positions[idx[1]], &p2 = low_.positions[idx[2]];
        out.position = b.x * p0 + b.y * p1 + b.z * p2;
        const glm::vec3 face = safeNormalize(glm::cross(p1 - p0, p2 - p0), glm::vec3(0.0f));
        const glm::vec3& n0 = low_.normals[idx[0]];
        const glm::vec3& n1 = low_.normals[idx[1]];
        const glm::vec3& n2 = low_.normals[idx[2]];
        out.normal = safeNormalize(b.x * n0 + b.y * n1 + b.z * n2, face);
        out.valid = glm::dot(out.normal, out.normal) > 0.5f && std::isfinite(out.position.x + out.position.y + out.position.z);
        if (settings_.cage) {
            const Mesh& cage = *settings_.cage;
            const std::uint32_t* c = &cage.indices[3 * tri];
            out.inwardOrigin = b.x * cage.positions[c[0]] + b.y * cage.positions[c[1]] + b.z * cage.positions[c[2]];
            // From the cage through the surface point; a cage touching the surface casts along -N.
            out.inwardDirection = safeNormalize(out.position - out.inwardOrigin, -out.normal);
        } else if (settings_.extrusion > 0.0f) {
            out.inwardOrigin = out.position + settings_.extrusion * out.normal;
            out.inwardDirection = -out.normal;
        }
        if (settings_.space == Space::Tangent) {
            if (settings_.tangents == TangentConvention::MikkTSpace) {
                // As the MIKKTSPACE shader sees it: everything interpolated, nothing renormalised.
                const TangentBasis basis = mikkTSpaceBasis(low_, idx, b, settings_.perVertexBitangent, settings_.normalizedBasis);
                out.tangent = basis.tangent;
                out.bitangent = basis.bitangent;
                out.frameNormal = basis.normal;
                out.sign = basis.sign;
            } else {
                for (int k = 0; k < 3; ++k) {
                    out.tangent += b[k] * glm::vec3(low_.tangents[idx[k]]);
                    out.bitangent += b[k] * low_.bitangents[idx[k]];
                }
            }
        }
        return out;
    }

    bool inward() const { return settings_.extrusion > 0.0f || settings_.cage != nullptr; }

    // A hit `a` on the ray (origin, dir), measured along the low-poly normal from the surface point.
    Hit makeHit(const RayAnswer& a, const glm::vec3& origin, const glm::vec3& dir, const SurfaceSample& s) const {
        Hit h = makeHit(a, 0.0f, origin + a.t * dir);
        h.t = glm::dot(h.position - s.position, s.normal);
        return h;
    }

    // A hit along the low-poly normal line at signed distance `signedT`.
    Hit makeHit(const RayAnswer& a, float signedT, const SurfaceSample& s) const {
        return makeHit(a, signedT, s.position + signedT * s.normal);
    }

    Hit makeHit(const RayAnswer& a, float signedT, const glm::vec3& position) const {
        Hit h;
        // Read from the mesh, not a per-triangle table: at 10M triangles a table costs half a gigabyte.
        const std::uint32_t* idx = &highMesh_.indices[3 * static_cast<std::size_t>(a.triangle)];
        const glm::vec3 &p0 = highMesh_.positions[idx[0]], &p1 = highMesh_.positions[idx[1]], &p2 = highMesh_.positions[idx[2]];
        const glm::vec3 b(1.0f - a.u - a.v, a.u, a.v);
        glm::vec3 geometric = safeNormalize(glm::cross(p1 - p0, p2 - p0), glm::vec3(0.0f));
        const glm::vec3 n = safeNormalize(
            b.x * highMesh_.normals[idx[0]] + b.y * highMesh_.normals[idx[1]] + b.z * highMesh_.normals[idx[2]], geometric);
        if (glm::dot(n, n) < 0.5f) return h;  // a degenerate triangle with zero normals: no usable hit
        if (glm::dot(geometric, n) < 0.0f) geometric = -geometric;
        h.found = true;
        h.t = signedT;
        h.position = position;
        h.triangle = a.triangle;
        h.barycentrics = b;
        h.normal = n;
        h.geometric = glm::dot(geometric, geometric) > 0.5f ? geometric : n;
        return h;
    }

    // Prefers `b` over `a` on equal distance (ATI upper case: the normal closer to the low-poly one).
    bool preferOnTie(const Hit& a, const Hit& b, const glm::vec3& lowNormal) const {
        if (!settings_.tieByNormal) return false;
        return glm::dot(b.normal, lowNormal) > glm::dot(a.normal, lowNormal);
    }

    void traceClosest(Stats& stats) {
        const std::size_t n = samples_.size();
        const bool extruded = inward();
        const bool back = !settings_.frontOnly && !extruded;
        queries_.resize(n * (back ? 2 : 1));
        answers_.resize(queries_.size());
        for (std::size_t i = 0; i < n; ++i) {
            const SurfaceSample& s = samples_[i];
            const float tfar = s.valid ? settings_.maxDistance : -1.0f;
            queries_[i] = extruded ? RayQuery{s.inwardOrigin, s.inwardDirection, tfar} : RayQuery{s.position, s.normal, tfar};
        }
        high_.intersect(queries_.data(), n, answers_.data(), packetMemory_);
        // Front hits once: the back rays are bounded by them, and they compete with the back hits.
        for (std::size_t i = 0; i < n; ++i) {
            const RayAnswer& f = answers_[i];
            const SurfaceSample& s = samples_[i];
            if (f.t < kInf) hits_[i] = extruded ? makeHit(f, s.inwardOrigin, s.inwardDirection, s) : makeHit(f, f.t, s);
        }
        if (back) {
            // Behind, only hits no further than the one in front can win: bound the search by it.
            const bool cutoff = settings_.minNormalCosine > -1.0f;
            for (std::size_t i = 0; i < n; ++i) {
                const SurfaceSample& s = samples_[i];
                const float front = answers_[i].t < kInf && (!cutoff || accepted(hits_[i], s.normal)) ? answers_[i].t : settings_.maxDistance;
                queries_[n + i] = {s.position, -s.normal, s.valid ? std::min(front, settings_.maxDistance) : -1.0f};
            }
            high_.intersect(queries_.data() + n, n, answers_.data() + n, packetMemory_);
        }
        for (std::size_t i = 0; i < n; ++i) {
            if (!samples_[i].valid) continue;
            stats.rays += back ? 2 : 1;
            const RayAnswer& f = answers_[i];
            const SurfaceSample& s = samples_[i];
            Hit front = hits_[i];
            Hit behind;
            if (back && answers_[n + i].t < kInf) behind = makeHit(answers_[n + i], -answers_[n + i].t, s);
            // A hit facing away from the low-poly normal is skipped: walk on along that ray.
            if (front.found && !accepted(front, s.normal)) {
                front = extruded ? firstAccepted(s.inwardOrigin, s.inwardDirection, f.t, true, s, stats)
                                 : firstAccepted(s.position, s.normal, f.t, false, s, stats);
            }
            if (behind.found && !accepted(behind, s.normal))
                behind = firstAccepted(s.position, -s.normal, answers_[n + i].t, false, s, stats, -1.0f);
            Hit& chosen = hits_[i];
            if (front.found && behind.found) {
                const float df = std::abs(front.t), db = std::abs(behind.t);
                chosen = db < df || (db == df && preferOnTie(front, behind, samples_[i].normal)) ? behind : front;
            } else {
                chosen = front.found ? front : behind;
            }
        }
    }

public:
    bool counting() const { return everything_ != nullptr; }
    // Also count samples whose rays meet another group first in `everything` (triangle groups in `groupOf`).
    void countCrossGroupIn(const RayScene& everything, const std::vector<std::uint32_t>& groupOf) {
        everything_ = &everything;
        everythingGroup_ = &groupOf;
    }

private:
    // Rays of each sample into the whole scene, bounded by the own hit's distance along that ray: any other
    // group's hit there is one a bake without groups would have preferred (closest rule).
    void countCrossGroup(Stats& stats) {
        const std::size_t n = samples_.size();
        const bool extruded = inward();
        const int directions = extruded || settings_.frontOnly ? 1 : 2;
        queries_.resize(n * directions);
        answers_.resize(queries_.size());
        for (std::size_t i = 0; i < n; ++i) {
            const SurfaceSample& s = samples_[i];
            const Hit& h = hits_[i];
            const glm::vec3 origin = extruded ? s.inwardOrigin : s.position;
            const float own = h.found ? glm::length(h.position - origin) : settings_.maxDistance;
            for (int d = 0; d < directions; ++d) {
                const glm::vec3 dir = extruded ? s.inwardDirection : (d == 0 ? s.normal : -s.normal);
                queries_[i * directions + d] = {origin, dir, s.valid ? own : -1.0f};
            }
        }
        everything_->intersect(queries_.data(), queries_.size(), answers_.data(), packetMemory_);
        for (std::size_t i = 0; i < n; ++i)
            for (int d = 0; d < directions; ++d) {
                const RayAnswer& a = answers_[i * directions + d];
                if (a.t < kInf && (*everythingGroup_)[a.triangle] != group_) {
                    ++stats.crossGroupSamples;
                    break;
                }
            }
    }

    bool accepted(const Hit& h, const glm::vec3& lowNormal) const {
        return glm::dot(h.normal, lowNormal) > settings_.minNormalCosine;
    }

    // The first hit past distance `after` along a ray that passes the cutoff.
    Hit firstAccepted(const glm::vec3& origin, const glm::vec3& dir, float after, bool extruded,
                      const SurfaceSample& sample, Stats& stats, float sign = 1.0f) const {
        const glm::vec3& lowNormal = sample.normal;
        const float step = 1e-6f * high_.extent();
        float tnear = after + std::max(step, after * 1e-6f);
        for (int layer = 0; layer < 64; ++layer) {
            const RayAnswer a = intersectOne(high_, origin, dir, tnear, settings_.maxDistance);
            ++stats.rays;
            if (!(a.t < kInf)) break;
            const Hit h = extruded ? makeHit(a, origin, dir, sample) : makeHit(a, sign * a.t, sample);
            if (h.found && accepted(h, lowNormal)) return h;
            tnear = a.t + std::max(step, a.t * 1e-6f);
        }
        return {};
    }

    // Rules that need every hit along the line: walk each direction hit by hit.
    void traceByRule(Stats& stats) {
        const float step = 1e-6f * high_.extent();
        std::vector<Hit> candidates;
        for (std::size_t i = 0; i < samples_.size(); ++i) {
            const SurfaceSample& s = samples_[i];
            if (!s.valid) continue;
            candidates.clear();
            for (int side = 0; side < (settings_.frontOnly ? 1 : 2); ++side) {
                const glm::vec3 dir = side == 0 ? s.normal : -s.normal;
                float tnear = 0.0f;
                for (int layer = 0; layer < 64; ++layer) {
                    const RayAnswer a = intersectOne(high_, s.position, dir, tnear, settings_.maxDistance);
                    ++stats.rays;
                    if (!(a.t < kInf)) break;
                    Hit h = makeHit(a, side == 0 ? a.t : -a.t, s);
                    if (h.found && accepted(h, s.normal)) candidates.push_back(h);
                    tnear = a.t + std::max(step, a.t * 1e-6f);
                }
            }
            hits_[i] = chooseByRule(candidates, s.normal);
        }
    }

    Hit chooseByRule(const std::vector<Hit>& hits, const glm::vec3& lowNormal) const {
        if (hits.empty()) return {};
        auto better = [&](const Hit& a, const Hit& b) {  // is b better than a?
            const float da = std::abs(a.t), db = std::abs(b.t);
            const float ca = glm::dot(a.normal, lowNormal), cb = glm::dot(b.normal, lowNormal);
            switch (settings_.rule) {
                case HitRule::Closest:
                    return db < da || (db == da && preferOnTie(a, b, lowNormal));
                case HitRule::Furthest:
                    return db > da || (db == da && preferOnTie(a, b, lowNormal));
                case HitRule::FurthestInFrontElseClosest: {
                    const bool fa = a.t >= 0.0f, fb = b.t >= 0.0f;
                    if (fa != fb) return fb;
                    if (fa) return db > da || (db == da && preferOnTie(a, b, lowNormal));
                    return db < da || (db == da && preferOnTie(a, b, lowNormal));
                }
                case HitRule::NormalClosestToLowRes:
                    return cb > ca || (cb == ca && db < da);
            }
            return false;
        };
        Hit best = hits.front();
        for (std::size_t k = 1; k < hits.size(); ++k)
            if (better(best, hits[k])) best = hits[k];
        return best;
    }

    // v in the sample's tangent basis [T B N] (not orthonormal in general): x with [T B N] x = v, so
    // the decode normalize(x.x*T + x.y*B + x.z*N) gives v back; normalised, as the map stores unit
    // vectors. MikkTSpace solves in double: its unnormalised basis can be badly conditioned.
    glm::vec3 toOutputSpace(const glm::vec3& v, const SurfaceSample& s) {
        if (settings_.space == Space::Object) return v;
        const glm::vec3 fallback(0.0f, 0.0f, 1.0f);
        if (settings_.tangents == TangentConvention::MikkTSpace) {
            const glm::dmat3 frame{glm::dvec3(s.tangent), glm::dvec3(s.bitangent), glm::dvec3(s.frameNormal)};
            const double det = glm::determinant(frame);
            const double scale = glm::length(frame[0]) * glm::length(frame[1]) * glm::length(frame[2]);
            if (std::abs(det) > 1e-6 * scale && std::isfinite(det)) {
                // Normalised before narrowing: a tiny basis gives components past float's range.
                const glm::dvec3 x = glm::inverse(frame) * glm::dvec3(v);
                const double length = glm::length(x);
                if (length > 0.0 && std::isfinite(length)) return glm::vec3(x / length);
            }
        } else {
            const glm::mat3 frame(s.tangent, s.bitangent, s.normal);
            const float det = glm::determinant(frame);
            const float scale = glm::length(s.tangent) * glm::length(s.bitangent);
            if (std::abs(det) > 1e-6f * scale && std::isfinite(det)) return safeNormalize(glm::inverse(frame) * v, fallback);
        }
        // A singular basis (tangent along the normal, or zero): an orthonormal one around the normal,
        // with the basis' handedness.
        ++degenerateFrames_;
        glm::vec3 t, b;
        orthonormalBasis(s.normal, t, b);
        t = safeNormalize(s.tangent - s.normal * glm::dot(s.normal, s.tangent), t);
        const glm::vec3 c = glm::cross(s.normal, t);
        if (settings_.tangents == TangentConvention::MikkTSpace) b = s.sign * c;
        else b = glm::dot(c, s.bitangent) < 0.0f ? -c : c;
        return safeNormalize(glm::vec3(glm::dot(v, t), glm::dot(v, b), glm::dot(v, s.normal)), fallback);
    }

    // Where sample k of a texel starts its hemisphere (or thickness) rays: the chosen hit, or the surface
    // point where it missed, nudged off the surface, with a frame around the normal (reversed: into the
    // surface). Not ok for an invalid sample or one Embree could not trace from.
    struct RayStart {
        glm::vec3 origin, tangent, bitangent, normal;
        float tnear = 0.0f;
        bool ok = false;
    };

    void prepareRayStarts(std::size_t texel, bool inward, float sceneExtent) {
        const std::size_t s = pattern_.size();
        const float side = inward ? -1.0f : 1.0f;
        starts_.resize(s);
        for (std::size_t k = 0; k < s; ++k) {
            RayStart& start = starts_[k];
            const SurfaceSample& sample = samples_[texel * s + k];
            start.ok = sample.valid;
            if (!sample.valid) continue;
            const Hit& hit = hits_[texel * s + k];
            const glm::vec3 origin = hit.found ? hit.position : sample.position;
            start.normal = side * (hit.found ? hit.normal : sample.normal);
            const glm::vec3 offsetNormal = side * (hit.found ? hit.geometric : sample.normal);
            // Float error of the hit point grows with its coordinates and the distance travelled.
            const float magnitude = std::max({std::abs(origin.x), std::abs(origin.y), std::abs(origin.z)});
            start.tnear = 4e-6f * (magnitude + std::abs(hit.t)) + 1e-9f * sceneExtent;
            orthonormalBasis(start.normal, start.tangent, start.bitangent);
            start.origin = origin + start.tnear * offsetNormal;
            // A direction weights the frame's vectors by at most 1 each: this bounds every one of them.
            start.ok = embreeCanTrace(start.origin, glm::abs(start.tangent) + glm::abs(start.bitangent) + glm::abs(start.normal));
        }
    }

    glm::vec3 direction(const RayStart& start, const glm::vec3& local) const {
        return local.x * start.tangent + local.y * start.bitangent + local.z * start.normal;
    }

    // The texel's rays of `pattern` under `rotation`, ray k from sample k % samples: emit(start, direction, k)
    // for each one whose start Embree can trace from.
    template <typename Emit> void hemisphereRays(std::size_t texel, const HemispherePattern& pattern,
                                                 const HemispherePattern::Rotation& rotation, bool inward, float sceneExtent,
                                                 Emit&& emit) {
        prepareRayStarts(texel, inward, sceneExtent);
        const std::size_t s = starts_.size(), n = pattern.size();
        localDirections_.resize(3 * n);
        float *lx = localDirections_.data(), *ly = lx + n, *lz = ly + n;
        pattern.locals(rotation, lx, ly, lz);
        for (std::size_t k = 0; k < n; ++k) {
            const RayStart& start = starts_[s == 1 ? 0 : k % s];
            if (start.ok) emit(start, direction(start, glm::vec3(lx[k], ly[k], lz[k])), static_cast<unsigned>(k));
        }
    }

    // Fraction of cosine-weighted hemisphere rays that escape, and the sum of the escaping directions
    // (when bentSum is given). Ray k starts from sample k % samples of the texel.
    float hemisphere(std::size_t texel, const HemispherePattern& pattern, std::uint32_t salt, glm::vec3* bentSum, Stats& stats) {
        const auto [x, y] = texels_[texel];
        const HemispherePattern::Rotation rotation =
            HemispherePattern::rotation(unitFloat(hashTexel(x, y, salt)), unitFloat(hashTexel(x, y, salt ^ 0x5bd1e995U)));
        occlusionRays_.resize(pattern.size());
        std::size_t cast = 0;
        hemisphereRays(texel, pattern, rotation, false, occluders_.extent(),
                       [&](const RayStart& start, const glm::vec3& dir, unsigned k) {
                           setRay(occlusionRays_[cast++], start.origin, dir, start.tnear, kInf, k);
                       });
        if (cast == 0) return 1.0f;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        rtcOccluded1M(occluders_.scene(), &context, occlusionRays_.data(), static_cast<unsigned>(cast), sizeof(RTCRay));
        std::size_t escaped = 0;
        if (bentSum) {
            glm::vec3 sum(0.0f);  // in a register, and in ray order: the same bits for any thread count
            for (std::size_t k = 0; k < cast; ++k) {
                const RTCRay& r = occlusionRays_[k];
                if (r.tfar >= 0.0f) {
                    ++escaped;
                    sum += glm::vec3(r.dir_x, r.dir_y, r.dir_z);
                }
            }
            *bentSum += sum;
        } else {
            for (std::size_t k = 0; k < cast; ++k) escaped += occlusionRays_[k].tfar >= 0.0f;
        }
        stats.occlusionRays += cast;
        stats.escapedRays += escaped;
        // Exactly 1 when every ray escapes and exactly 0 when none does.
        return escaped == cast ? 1.0f : static_cast<float>(escaped) / static_cast<float>(cast);
    }

    void finishTexel(std::size_t i, Stats& stats) {
        const std::size_t s = pattern_.size();
        const auto [x, y] = slots_[i];  // where it goes; texels_[i] is where it is
        glm::vec3 sum(0.0f), firstValid(0.0f);
        double displacement = 0.0;
        int valid = 0;
        std::uint8_t quality = kHit;
        std::size_t centre = s;  // first valid sample
        for (std::size_t k = 0; k < s; ++k) {
            const SurfaceSample& sample = samples_[i * s + k];
            if (!sample.valid) continue;
            const Hit& hit = hits_[i * s + k];
            glm::vec3 n = sample.normal;
            if (hit.found) {
                ++stats.hits;
                if (glm::dot(hit.normal, sample.normal) <= 0.0f) {
                    ++stats.facingAwayHits;
                    quality = std::max<std::uint8_t>(quality, kFacingAway);
                }
                n = hit.normal;
                if (settings_.perturbHighNormal)
                    n = safeNormalize(settings_.perturbHighNormal(hit.triangle, hit.barycentrics, n), n);
                displacement += hit.t;
            } else {
                ++stats.misses;
                quality = std::max<std::uint8_t>(quality, kMissed);
            }
            const glm::vec3 out = toOutputSpace(n, sample);
            if (valid == 0) {
                firstValid = out;
                centre = k;
            }
            sum += out;
            ++valid;
        }
        const std::size_t pixel = static_cast<std::size_t>(y) * maps_.width + x;
        if (valid == 0) {
            ++stats.degenerateTexels;
            return;  // background; dilation fills it
        }
        ++stats.coveredTexels;
        maps_.coverage[pixel] = 1;
        maps_.quality[pixel] = quality;
        const glm::vec3 normal = safeNormalize(sum, firstValid);
        float* np = maps_.normals.at(x, y);
        np[0] = normal.x;
        np[1] = normal.y;
        np[2] = normal.z;
        if (settings_.displacement) *maps_.displacement.at(x, y) = static_cast<float>(displacement / valid);
        bakeExtras(i, x, y, stats);

        const SurfaceSample& frameSample = samples_[i * s + centre];
        const bool shared = settings_.bentRays > 0 && settings_.bentRays == settings_.occlusionRays;
        if (settings_.occlusionRays > 0) {
            glm::vec3 bent(0.0f);
            *maps_.occlusion.at(x, y) = hemisphere(i, occlusionPattern_, 0x243F6A88U, shared ? &bent : nullptr, stats);
            if (shared) writeBent(x, y, bent, frameSample, normal);
        }
        if (settings_.bentRays > 0 && !shared) {
            glm::vec3 bent(0.0f);
            hemisphere(i, bentPattern_, 0x85A308D3U, &bent, stats);
            writeBent(x, y, bent, frameSample, normal);
        }
    }

    void writeBent(int x, int y, const glm::vec3& bentSum, const SurfaceSample& frame, const glm::vec3& normal) {
        const glm::vec3 bent = glm::dot(bentSum, bentSum) > 1e-20f ? toOutputSpace(safeNormalize(bentSum, frame.normal), frame) : normal;
        float* p = maps_.bentNormals.at(x, y);
        p[0] = bent.x;
        p[1] = bent.y;
        p[2] = bent.z;
    }

    // Curvature, position and thickness of texel i into pixel (x, y) (docs/bake.md, "Maps").
    void bakeExtras(std::size_t i, int x, int y, Stats& stats) {
        const std::size_t s = pattern_.size();
        if (settings_.curvature || settings_.position) {
            double curvature = 0.0;
            glm::dvec3 position(0.0);
            int curved = 0, placed = 0;
            for (std::size_t k = 0; k < s; ++k) {
                const SurfaceSample& sample = samples_[i * s + k];
                if (!sample.valid) continue;
                const Hit& hit = hits_[i * s + k];
                if (hit.found && settings_.curvature) {
                    const std::uint32_t* c = &highMesh_.indices[3 * static_cast<std::size_t>(hit.triangle)];
                    curvature += hit.barycentrics.x * highCurvature_[c[0]] + hit.barycentrics.y * highCurvature_[c[1]] +
                                 hit.barycentrics.z * highCurvature_[c[2]];
                    ++curved;
                }
                position += glm::dvec3(hit.found ? hit.position : sample.position);
                ++placed;
            }
            // A miss has no high-poly surface: flat.
            if (settings_.curvature) *maps_.curvature.at(x, y) = curved ? static_cast<float>(curvature / curved) : 0.0f;
            if (settings_.position && placed) {
                const Bounds& b = settings_.positionBounds;
                float* p = maps_.position.at(x, y);
                for (int c = 0; c < 3; ++c) {
                    const double extent = static_cast<double>(b.max[c]) - b.min[c];
                    const double v = extent > 0.0 ? (position[c] / placed - b.min[c]) / extent : 0.5;
                    p[c] = static_cast<float>(std::clamp(v, 0.0, 1.0));
                }
            }
        }
        if (settings_.thicknessRays > 0) *maps_.thickness.at(x, y) = thickness(i, stats);
    }

    // Mean distance to the first surface along cosine-weighted rays into the surface (around the
    // reversed high-poly normal), each capped at thicknessDistance, over that cap. Ray k starts from
    // sample k % samples of the texel, like the hemisphere rays.
    float thickness(std::size_t texel, Stats& stats) {
        const int count = settings_.thicknessRays;
        if (thicknessPattern_.size() != static_cast<std::size_t>(count)) thicknessPattern_ = HemispherePattern(hammersley(count));
        const float cap = settings_.thicknessDistance;
        const auto [x, y] = texels_[texel];
        const HemispherePattern::Rotation rotation =
            HemispherePattern::rotation(unitFloat(hashTexel(x, y, 0x13198A2EU)), unitFloat(hashTexel(x, y, 0x03707344U)));
        thicknessRays_.resize(thicknessPattern_.size());
        std::size_t cast = 0;
        // Inward: just inside, off the surface it starts on.
        hemisphereRays(texel, thicknessPattern_, rotation, true, high_.extent(),
                       [&](const RayStart& start, const glm::vec3& dir, unsigned k) {
                           setRayHit(thicknessRays_[cast++], start.origin, dir, start.tnear, cap, k);
                       });
        if (cast == 0) return 1.0f;
        RTCIntersectContext context;
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_INCOHERENT;
        rtcIntersect1M(high_.scene(), &context, thicknessRays_.data(), static_cast<unsigned>(cast), sizeof(RTCRayHit));
        double sum = 0.0;  // in ray order: the same bits for any thread count
        for (std::size_t k = 0; k < cast; ++k) {
            const RTCRayHit& r = thicknessRays_[k];
            sum += r.hit.geomID != RTC_INVALID_GEOMETRY_ID ? std::min(r.ray.tfar, cap) : cap;
        }
        stats.thicknessRays += cast;
        return static_cast<float>(std::clamp(sum / (static_cast<double>(cast) * cap), 0.0, 1.0));
    }

    const Mesh& low_;
    const RayScene& high_;
    const Mesh& highMesh_;
    const std::vector<float>& highCurvature_;  // per high-poly vertex, when the curvature map is baked
    const RayScene& occluders_;
    const std::vector<std::uint32_t>& triangleGroup_;
    std::uint32_t group_;
    const BakeOptions& settings_;
    const UvRaster& raster_;
    Maps& maps_;
    std::vector<glm::vec2> pattern_;
    HemispherePattern occlusionPattern_, bentPattern_;
    std::vector<RayStart> starts_;
    std::vector<float> localDirections_;  // x, y and z of a texel's hemisphere directions
    // Per-tile scratch.
    std::vector<std::pair<int, int>> texels_, slots_;
    std::vector<SurfaceSample> samples_;
    std::vector<Hit> hits_;
    std::vector<RayQuery> queries_;
    std::vector<RayAnswer> answers_;
    std::vector<RTCRay> occlusionRays_;
    RayPacketMemory packetMemory_;
    std::uint64_t degenerateFrames_ = 0;
    const RayScene* everything_ = nullptr;
    const std::vector<std::uint32_t>* everythingGroup_ = nullptr;
    // Thickness scratch (bakeExtras).
    HemispherePattern thicknessPattern_;
    std::vector<RTCRayHit> thicknessRays_;
};


void checkSettings(const Mesh& low, const BakeOptions& s) {
    if (s.width < 1 || s.height < 1 || s.width > 32768 || s.height > 32768)
        throw Error(fmt::format("bake: the map size {}x{} is outside 1..32768", s.width, s.height));
    if (s.samples < 1 || s.samples > 1024) throw Error(fmt::format("bake: {} samples per texel is outside 1..1024", s.samples));
    if (s.sampleOffsets.size() > 1024) throw Error("bake: more than 1024 sample offsets per texel");
    for (const glm::vec2& o : s.sampleOffsets)
        if (!(std::abs(o.x) <= 0.5f && std::abs(o.y) <= 0.5f)) throw Error("bake: sample offsets must lie inside the texel");
    if (s.occlusionRays < 0 || s.occlusionRays > 1 << 20 || s.bentRays < 0 || s.bentRays > 1 << 20)
        throw Error("bake: hemisphere ray counts must be from 0 to 1048576");
    if (!(s.maxDistance > 0.0f)) throw Error("bake: the maximum distance must be positive");
    if (!(s.extrusion >= 0.0f) || !std::isfinite(s.extrusion)) throw Error("bake: the extrusion must be a finite distance >= 0");
    if (s.dilate < 0) throw Error("bake: dilation must be >= 0 texels");
    if (s.threads < 0) throw Error("bake: the thread count must be >= 0");
    if (s.thicknessRays < 0 || s.thicknessRays > 1 << 20) throw Error("bake: thickness ray counts must be from 0 to 1048576");
    if (!(s.thicknessDistance >= 0.0f) || !std::isfinite(s.thicknessDistance))
        throw Error("bake: the thickness distance must be a finite distance >= 0");
    if (!(s.curvatureScale >= 0.0f) || !std::isfinite(s.curvatureScale))
        throw Error("bake: the curvature scale must be a finite length >= 0");
    if (!low.hasUvs()) throw Error("bake: the low-poly mesh has no uvs to bake into");
    if (s.cage && s.cage->triangleCount() != low.triangleCount())
        throw Error(fmt::format("bake: the cage has {} triangles, the low-poly mesh {}; they must match one to one",
                                s.cage->triangleCount(), low.triangleCount()));
    if (s.space == Space::Tangent && !low.hasTangentFrames())
        throw Error("bake: tangent space needs tangent frames on the low-poly mesh");
}

}  // namespace

namespace {

// Hemisphere rays (any hit: ties do not matter) at least 8 times the closest-hit rays of a texel: building
// the BVH on every thread then saves more than the tie rule costs the closest-hit rays. The bunny at 256^2
// with 64 occlusion rays: BVH 57 -> ~30 ms on 2 cores. Of two equidistant triangles (a ray through a shared
// edge) such a bake reports the lower index, a one-thread BVH the one its layout meets first: the same
// normal on smooth meshes up to rounding, the other face's on split ones.
bool hemisphereRaysDominate(const BakeOptions& s) {
    const std::size_t samples = s.sampleOffsets.empty() ? static_cast<std::size_t>(std::max(1, s.samples)) : s.sampleOffsets.size();
    const std::size_t hemisphere = static_cast<std::size_t>(s.occlusionRays) +
                                   (s.bentRays != s.occlusionRays ? static_cast<std::size_t>(s.bentRays) : 0) +
                                   static_cast<std::size_t>(std::max(0, s.thicknessRays));
    return hemisphere >= 8 * 2 * samples;
}

}  // namespace

struct PreparedHigh::Impl {
    Mesh withNormals;  // used only when the input has no normals
    const Mesh* mesh = nullptr;
    std::unique_ptr<RayScene> scene;
    std::vector<float> vertexCurvature;  // mean curvature per vertex, filled by prepareCurvature
    std::once_flag curvatureOnce;
};

PreparedHigh::PreparedHigh(const Mesh& high, bool buildOnEveryThread) : impl_(std::make_unique<Impl>()) {
    impl_->mesh = &high;
    if (!high.hasNormals()) {
        impl_->withNormals = high;
        computeSmoothNormals(impl_->withNormals);
        impl_->mesh = &impl_->withNormals;
    }
    impl_->scene = std::make_unique<RayScene>(*impl_->mesh, buildOnEveryThread ? RayScene::Layout::Parallel : RayScene::Layout::BySize);
}

PreparedHigh::~PreparedHigh() = default;

const Mesh& PreparedHigh::mesh() const { return *impl_->mesh; }

void PreparedHigh::prepareCurvature() const {
    Impl& impl = *impl_;
    std::call_once(impl.curvatureOnce, [&impl] { impl.vertexCurvature = vertexMeanCurvature(*impl.mesh); });
}

namespace {

// The extra maps' defaults resolved against the high-poly meshes (their joint bounds): what the tiles read.
BakeOptions resolveExtras(const BakeOptions& settings, const std::vector<const Mesh*>& highs) {
    BakeOptions r = settings;
    if (settings.heightMap) r.displacement = true;  // the height map is the displacement, normalised
    const bool noBox = settings.positionBounds.min == settings.positionBounds.max;
    const bool needBounds = (settings.thicknessRays > 0 && settings.thicknessDistance == 0.0f) ||
                            (settings.position && noBox) || (settings.curvature && settings.curvatureScale == 0.0f);
    if (!needBounds) return r;
    Bounds box;
    bool first = true;
    for (const Mesh* m : highs) {
        if (!m || m->positions.empty()) continue;
        const Bounds b = m->bounds();
        box.min = first ? b.min : glm::min(box.min, b.min);
        box.max = first ? b.max : glm::max(box.max, b.max);
        first = false;
    }
    const float diagonal = glm::length(box.max - box.min);
    if (r.thicknessDistance == 0.0f) r.thicknessDistance = diagonal > 0.0f && std::isfinite(diagonal) ? diagonal / 10.0f : 1.0f;
    if (noBox) r.positionBounds = box;
    if (r.curvatureScale == 0.0f) r.curvatureScale = defaultCurvatureScale(box);
    return r;
}

// After the bake (and dilation): the height map, the resolved values, and no displacement not asked for.
void finishExtras(Maps& maps, const BakeOptions& asked, const BakeOptions& resolved) {
    maps.curvatureScale = resolved.curvatureScale;
    maps.thicknessDistance = resolved.thicknessDistance;
    maps.positionBounds = resolved.positionBounds;
    if (asked.heightMap) maps.heightMap = encodeHeight(maps.displacement, maps.coverage, &maps.heightMin, &maps.heightMax);
    if (!asked.displacement) maps.displacement = Image();
}

}  // namespace

namespace {

Maps emptyMaps(const BakeOptions& settings, int width, int height) {
    Maps maps;
    maps.width = width;
    maps.height = height;
    maps.normals = Image(width, height, 3, 0.0f);
    if (settings.occlusionRays > 0) maps.occlusion = Image(width, height, 1, 1.0f);
    if (settings.bentRays > 0) maps.bentNormals = Image(width, height, 3, 0.0f);
    if (settings.displacement) maps.displacement = Image(width, height, 1, 0.0f);
    if (settings.curvature) maps.curvature = Image(width, height, 1, 0.0f);
    if (settings.thicknessRays > 0) maps.thickness = Image(width, height, 1, 1.0f);
    if (settings.position) maps.position = Image(width, height, 3, 0.0f);
    maps.coverage.assign(static_cast<std::size_t>(width) * height, 0);
    maps.quality.assign(maps.coverage.size(), kHit);
    return maps;
}

const Mesh& withNormals(const Mesh& mesh, Mesh& copy) {
    if (mesh.hasNormals()) return mesh;
    copy = mesh;
    computeSmoothNormals(copy);
    return copy;
}

}  // namespace

namespace {

void checkGroups(const Mesh& low, const BakeGroups& groups) {
    if (groups.high.empty()) throw Error("bake: no high-poly group to bake against");
    for (const PreparedHigh* h : groups.high)
        if (!h) throw Error("bake: a group has no high-poly side");
    if (groups.high.size() == 1 && groups.triangleGroup.empty()) return;
    if (groups.triangleGroup.size() != low.triangleCount())
        throw Error(fmt::format("bake: {} group entries for {} low-poly triangles; expected one per triangle",
                                groups.triangleGroup.size(), low.triangleCount()));
    if (groups.everything && groups.everythingGroup.size() != groups.everything->mesh().triangleCount())
        throw Error(fmt::format("bake: {} group entries for the {} triangles of the whole scene", groups.everythingGroup.size(),
                                groups.everything->mesh().triangleCount()));
    for (std::uint32_t g : groups.everythingGroup)
        if (g > groups.high.size()) throw Error("bake: a triangle of the whole scene is in a group that does not exist");
    for (std::uint32_t g : groups.triangleGroup)
        if (g >= groups.high.size())
            throw Error(fmt::format("bake: a low-poly triangle is in group {}, but there are {} groups", g, groups.high.size()));
}

// A bake against prepared groups, or against `highIn` prepared while the uvs rasterise.
Maps bakeWith(const Mesh& lowIn, const BakeGroups* groupsIn, const Mesh* highIn, const BakeOptions& settings, Stats* statsOut,
              std::vector<Stats>* groupStatsOut) {
    const auto start = std::chrono::steady_clock::now();
    checkSettings(lowIn, settings);
    if (groupsIn) checkGroups(lowIn, *groupsIn);
    Mesh lowCopy;
    const Mesh* low = &withNormals(lowIn, lowCopy);

    const int threads = settings.threads > 0 ? settings.threads : tbb::info::default_concurrency();
    tbb::task_arena arena(threads);

    Maps maps = emptyMaps(settings, settings.width, settings.height);

    // The BVH builds (on one thread, or on every thread with the tie rule: RayScene::Layout) while the uvs
    // rasterise.
    std::unique_ptr<PreparedHigh> owned;
    UvRaster raster;
    using Clock = std::chrono::steady_clock;
    const auto seconds = [](Clock::time_point from, Clock::time_point to) { return std::chrono::duration<double>(to - from).count(); };
    Stats total;
    arena.execute([&] {
        tbb::task_group group;
        if (!groupsIn)
            group.run([&] {
                const auto t0 = Clock::now();
                owned = std::make_unique<PreparedHigh>(*highIn, hemisphereRaysDominate(settings));
                total.bvhSeconds = seconds(t0, Clock::now());
            });
        const auto t0 = Clock::now();
        raster = rasterizeUvs(*low, settings.width, settings.height, settings.conservative);
        total.rasterSeconds = seconds(t0, Clock::now());
        group.wait();
    });
    const auto traceStart = Clock::now();
    BakeGroups single;
    if (!groupsIn) single.high = {owned.get()};
    const BakeGroups& groups = groupsIn ? *groupsIn : single;
    const std::size_t groupCount = groups.high.size();
    const RayScene& occluders = groups.occluders ? *groups.occluders->impl().scene : *groups.high[0]->impl().scene;

    const int tilesX = (settings.width + kTile - 1) / kTile, tilesY = (settings.height + kTile - 1) / kTile;
    const int tileCount = tilesX * tilesY;
    std::vector<Stats> groupStats(groupCount);
    std::mutex statsMutex;
    std::atomic<int> tilesDone{0};
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<int>(0, tileCount, 1), [&](const tbb::blocked_range<int>& range) {
            std::vector<std::unique_ptr<TileBaker>> bakers(groupCount);
            std::vector<Stats> local(groupCount);
            for (int tile = range.begin(); tile != range.end(); ++tile) {
                const int tx = tile % tilesX, ty = tile / tilesX;
                for (std::size_t g = 0; g < groupCount; ++g) {
                    const PreparedHigh::Impl& high = groups.high[g]->impl();
                    if (!bakers[g])
                        bakers[g] = std::make_unique<TileBaker>(*low, *high.scene, high.vertexCurvature,
                                                                groups.occluders ? occluders : *high.scene, groups.triangleGroup,
                                                                static_cast<std::uint32_t>(g), settings, raster, maps);
                    if (!bakers[g]->counting() && groups.everything)
                        bakers[g]->countCrossGroupIn(*groups.everything->impl().scene, groups.everythingGroup);
                    bakers[g]->bakeTile(tx * kTile, ty * kTile, std::min(settings.width, (tx + 1) * kTile),
                                        std::min(settings.height, (ty + 1) * kTile), local[g]);
                }
                const int done = ++tilesDone;
                if (settings.progress) {
                    std::lock_guard<std::mutex> lock(statsMutex);
                    settings.progress(static_cast<double>(done) / tileCount);
                }
            }
            std::lock_guard<std::mutex> lock(statsMutex);
            for (std::size_t g = 0; g < groupCount; ++g) groupStats[g] += local[g];
        });
    });
    for (const Stats& g : groupStats) total += g;
    const auto dilateStart = Clock::now();
    total.traceSeconds = seconds(traceStart, dilateStart);
    if (settings.dilate > 0) arena.execute([&] { total.dilatedTexels = dilate(maps, settings.dilate); });
    total.dilateSeconds = seconds(dilateStart, Clock::now());

    total.texels = static_cast<std::uint64_t>(settings.width) * settings.height;
    total.degenerateUvTriangles = raster.degenerateTriangles;
    total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (statsOut) *statsOut = total;
    if (groupStatsOut) *groupStatsOut = std::move(groupStats);
    return maps;
}

}  // namespace

Maps bake(const Mesh& low, const Mesh& high, const BakeOptions& settings, Stats* stats) {
    if (settings.curvature) {
        // Curvature lives on the prepared side: prepare it first (the BVH no longer overlaps the uv raster).
        const auto start = std::chrono::steady_clock::now();
        std::unique_ptr<PreparedHigh> prepared;
        tbb::task_arena(settings.threads > 0 ? settings.threads : tbb::info::default_concurrency()).execute([&] {
            prepared = std::make_unique<PreparedHigh>(high);
            prepared->prepareCurvature();
        });
        const double preparing = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        Maps maps = bake(low, *prepared, settings, stats);
        if (stats) stats->seconds += preparing;
        return maps;
    }
    const BakeOptions resolved = resolveExtras(settings, {&high});
    Maps maps = bakeWith(low, nullptr, &high, resolved, stats, nullptr);
    finishExtras(maps, settings, resolved);
    return maps;
}

Maps bake(const Mesh& low, const PreparedHigh& high, const BakeOptions& settings, Stats* stats) {
    BakeGroups groups;
    groups.high = {&high};
    return bake(low, groups, settings, stats, nullptr);
}

Maps bake(const Mesh& low, const BakeGroups& groups, const BakeOptions& settings, Stats* stats, std::vector<Stats>* groupStats) {
    std::vector<const Mesh*> highs;
    for (const PreparedHigh* h : groups.high) {
        if (!h) continue;  // bakeWith refuses it
        highs.push_back(&h->mesh());
        if (settings.curvature) h->prepareCurvature();
    }
    const BakeOptions resolved = resolveExtras(settings, highs);
    Maps maps = bakeWith(low, &groups, nullptr, resolved, stats, groupStats);
    finishExtras(maps, settings, resolved);
    return maps;
}

Maps bakeTexels(const Mesh& lowIn, const PreparedHigh& high, const BakeOptions& asked, const UvRaster& raster,
                const std::vector<glm::ivec2>& texels, Stats* statsOut) {
    const auto start = std::chrono::steady_clock::now();
    if (asked.curvature) high.prepareCurvature();
    const BakeOptions settings = resolveExtras(asked, {&high.mesh()});  // no height map: it needs the whole map
    checkSettings(lowIn, settings);
    if (raster.width != settings.width || raster.height != settings.height)
        throw Error("bakeTexels: the uv raster is not of the map size");
    for (const glm::ivec2& t : texels)
        if (t.x < 0 || t.y < 0 || t.x >= settings.width || t.y >= settings.height)
            throw Error(fmt::format("bakeTexels: texel ({}, {}) is outside the map", t.x, t.y));
    Mesh lowCopy;
    const Mesh& low = withNormals(lowIn, lowCopy);
    Maps maps = emptyMaps(settings, static_cast<int>(texels.size()), texels.empty() ? 0 : 1);
    const int threads = settings.threads > 0 ? settings.threads : tbb::info::default_concurrency();
    tbb::task_arena arena(threads);
    Stats total;
    std::mutex statsMutex;
    const std::size_t chunk = 256;
    arena.execute([&] {
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, texels.size(), chunk), [&](const tbb::blocked_range<std::size_t>& r) {
            const std::vector<std::uint32_t> everyTriangle;
            TileBaker baker(low, *high.impl().scene, high.impl().vertexCurvature, *high.impl().scene, everyTriangle, 0, settings,
                            raster, maps);
            Stats local;
            for (std::size_t first = r.begin(); first < r.end(); first += chunk)
                baker.bakeList(texels, first, std::min(r.end(), first + chunk), local);
            std::lock_guard<std::mutex> lock(statsMutex);
            total += local;
        });
    });
    total.texels = texels.size();
    total.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (statsOut) *statsOut = total;
    return maps;
}

Stats& Stats::operator+=(const Stats& s) {
    texels += s.texels;
    coveredTexels += s.coveredTexels;
    dilatedTexels += s.dilatedTexels;
    samples += s.samples;
    rays += s.rays;
    hits += s.hits;
    misses += s.misses;
    occlusionRays += s.occlusionRays;
    escapedRays += s.escapedRays;
    degenerateUvTriangles += s.degenerateUvTriangles;
    degenerateTexels += s.degenerateTexels;
    degenerateFrames += s.degenerateFrames;
    facingAwayHits += s.facingAwayHits;
    thicknessRays += s.thicknessRays;
    crossGroupSamples += s.crossGroupSamples;
    seconds += s.seconds;
    rasterSeconds += s.rasterSeconds;
    bvhSeconds += s.bvhSeconds;
    traceSeconds += s.traceSeconds;
    dilateSeconds += s.dilateSeconds;
    return *this;
}

Image encodeVectors(const Image& vectors, const std::vector<std::uint8_t>& coverage, glm::vec3 background,
                    const Image& alpha) {
    const int channels = alpha.empty() ? 3 : 4;
    Image out(vectors.width, vectors.height, channels);
    for (int y = 0; y < vectors.height; ++y)
        for (int x = 0; x < vectors.width; ++x) {
            const std::size_t pixel = static_cast<std::size_t>(y) * vectors.width + x;
            const float* v = vectors.at(x, y);
            float* o = out.at(x, y);
            for (int c = 0; c < 3; ++c) {
                const float e = coverage[pixel] ? v[c] * 0.5f + 0.5f : background[c];
                o[c] = std::isfinite(e) ? std::clamp(e, 0.0f, 1.0f) : 0.5f;
            }
            if (channels == 4) o[3] = *alpha.at(x, y);
        }
    return out;
}

Image encodeVectors(const Image& vectors, const std::vector<std::uint8_t>& coverage, glm::vec3 background,
                    bool greenDown, const Image& alpha) {
    if (!greenDown) return encodeVectors(vectors, coverage, background, alpha);
    Image flipped = vectors;
    for (int y = 0; y < flipped.height; ++y)
        for (int x = 0; x < flipped.width; ++x) flipped.at(x, y)[1] = -flipped.at(x, y)[1];
    return encodeVectors(flipped, coverage, background, alpha);
}

Image encodeDisplacement(const Image& displacement, float range) {
    Image out(displacement.width, displacement.height, 1);
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
        out.pixels[i] = range > 0.0f ? std::clamp(0.5f + displacement.pixels[i] / (2.0f * range), 0.0f, 1.0f) : 0.5f;
    return out;
}

float displacementRange(const Image& displacement) {
    float range = 0.0f;
    for (float d : displacement.pixels) range = std::max(range, std::abs(d));
    return range;
}

Image encodeDisplacement(const Image& displacement, float* rangeOut) {
    const float range = displacementRange(displacement);
    if (rangeOut) *rangeOut = range;
    return encodeDisplacement(displacement, range);
}

Image encodeCurvature(const Image& curvature, float scale) {
    Image out(curvature.width, curvature.height, 1);
    for (std::size_t i = 0; i < out.pixels.size(); ++i) {
        const float e = 0.5f + 0.5f * curvature.pixels[i] * scale;
        out.pixels[i] = std::isfinite(e) ? std::clamp(e, 0.0f, 1.0f) : 0.5f;
    }
    return out;
}

Image encodeHeight(const Image& displacement, const std::vector<std::uint8_t>& coverage, float* minOut, float* maxOut) {
    float lo = std::numeric_limits<float>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < displacement.pixels.size(); ++i)
        if (coverage[i]) {
            lo = std::min(lo, displacement.pixels[i]);
            hi = std::max(hi, displacement.pixels[i]);
        }
    if (!(lo <= hi)) lo = hi = 0.0f;  // nothing covered
    Image out(displacement.width, displacement.height, 1, 0.0f);
    for (std::size_t i = 0; i < out.pixels.size(); ++i)
        if (coverage[i]) out.pixels[i] = hi > lo ? std::clamp((displacement.pixels[i] - lo) / (hi - lo), 0.0f, 1.0f) : 0.5f;
    if (minOut) *minOut = lo;
    if (maxOut) *maxOut = hi;
    return out;
}

}  // namespace nm::bake
