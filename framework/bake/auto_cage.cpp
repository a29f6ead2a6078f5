#include "bake/auto_cage.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "bake/ray_scene.h"
#include "core/error.h"
#include "geometry/normals.h"

namespace nm::bake {

namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// One low-poly surface point to measure: barycentrics in triangle `triangle`.
struct CageSample {
    std::uint32_t triangle = 0;
    glm::vec3 b{0.0f};
};

struct Measured {
    float lambda = 0.0f;  // how far out along the direction the high-poly reaches here
    bool capped = false;
    int rays = 0;
};

class Measurer {
public:
    Measurer(const RayScene& high, float limit) : high_(high), mesh_(high.mesh()), limit_(limit) {
        step_ = 1e-6f * high.extent();
    }

    // The distance out along u from p that the cage must reach (see makeAutoCage in the header).
    Measured measure(const glm::vec3& p, const glm::vec3& u) const {
        Measured m;
        RayScene::Hit hit;
        ++m.rays;
        if (!high_.intersect(p, u, 0.0f, kInf, &hit)) return m;
        if (leaves(hit, u)) return capped(hit.t, m);
        if (hit.t > limit_) return m;  // in front, but far: another part of the model
        // Outside the high-poly with a part in front: enclose it only when it is nearer than the surface behind.
        RayScene::Hit behind;
        ++m.rays;
        if (high_.intersect(p, -u, 0.0f, hit.t, &behind)) return m;
        float tnear = hit.t + std::max(step_, hit.t * 1e-6f);
        for (int layer = 0; layer < 16; ++layer) {
            RayScene::Hit next;
            ++m.rays;
            if (!high_.intersect(p, u, tnear, kInf, &next)) break;
            if (leaves(next, u)) return capped(next.t, m);
            tnear = next.t + std::max(step_, next.t * 1e-6f);
        }
        return capped(kInf, m);  // entered and never left (an open high-poly): as far as allowed
    }

private:
    Measured capped(float t, Measured m) const {
        m.capped = t > limit_;
        m.lambda = std::min(t, limit_);
        return m;
    }

    // Whether the ray along u leaves the high-poly solid at this hit: the face normal, turned to the side of
    // the interpolated normal when the mesh has normals (more trustworthy than a scan's winding).
    bool leaves(const RayScene::Hit& h, const glm::vec3& u) const {
        const std::uint32_t* i = &mesh_.indices[3 * h.triangle];
        const glm::vec3 &p0 = mesh_.positions[i[0]], &p1 = mesh_.positions[i[1]], &p2 = mesh_.positions[i[2]];
        glm::vec3 n = glm::cross(p1 - p0, p2 - p0);
        if (mesh_.hasNormals()) {
            const glm::vec3 s = h.barycentrics.x * mesh_.normals[i[0]] + h.barycentrics.y * mesh_.normals[i[1]] +
                                h.barycentrics.z * mesh_.normals[i[2]];
            if (glm::dot(s, n) < 0.0f) n = -n;
        }
        return glm::dot(n, u) > 0.0f;
    }

    const RayScene& high_;
    const Mesh& mesh_;
    float limit_;
    float step_;
};

glm::vec3 normalizedOr(const glm::dvec3& v, const glm::vec3& fallback) {
    const double length = glm::length(v);
    return length > 1e-30 && std::isfinite(length) ? glm::vec3(v / length) : fallback;
}

float meanEdgeLength(const Mesh& m) {
    double sum = 0.0;
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
        const std::uint32_t* i = &m.indices[3 * t];
        const glm::dvec3 a(m.positions[i[0]]), b(m.positions[i[1]]), c(m.positions[i[2]]);
        sum += glm::length(b - a) + glm::length(c - b) + glm::length(a - c);
    }
    return static_cast<float>(sum / (3.0 * std::max<std::size_t>(1, m.triangleCount())));
}

void summarise(std::vector<float> v, float& lo, float& median, float& hi) {
    if (v.empty()) return;
    std::sort(v.begin(), v.end());
    lo = v.front();
    hi = v.back();
    median = v[v.size() / 2];
}

}  // namespace

Mesh offsetCage(const Mesh& low, const std::vector<glm::vec3>& directions, const std::vector<float>& offsets) {
    Mesh cage;
    cage.positions.resize(low.vertexCount());
    for (std::size_t v = 0; v < low.vertexCount(); ++v) cage.positions[v] = low.positions[v] + offsets[v] * directions[v];
    cage.normals = directions;
    cage.indices = low.indices;
    return cage;
}

Mesh makeAutoCage(const Mesh& low, const Mesh& high, const AutoCageOptions& options, AutoCageStats* stats) {
    if (high.triangleCount() == 0) throw Error("auto cage: the high-poly mesh has no triangles");
    const RayScene scene(high);
    return makeAutoCage(low, scene, options, stats);
}

Mesh makeAutoCage(const Mesh& low, const RayScene& high, const AutoCageOptions& options, AutoCageStats* stats) {
    const auto start = std::chrono::steady_clock::now();
    if (low.triangleCount() == 0) throw Error("auto cage: the low-poly mesh has no triangles");
    if (high.mesh().triangleCount() == 0) throw Error("auto cage: the high-poly mesh has no triangles");
    const std::size_t n = low.vertexCount();

    // Vertices at one position (bit for bit) move together: the cage stays closed across split vertices.
    std::vector<std::uint32_t> groupOf, firstOf;
    const std::size_t g = groupByPosition(low.positions, groupOf);
    firstOf.assign(g, 0);
    for (std::size_t v = n; v-- > 0;) firstOf[groupOf[v]] = static_cast<std::uint32_t>(v);

    // Angle-weighted face normals: independent of how a flat face is triangulated (a box corner gets the
    // diagonal whatever its faces' diagonals), and the mean of the split normals at a hard edge.
    std::vector<glm::dvec3> sum(g, glm::dvec3(0.0)), normalSum(g, glm::dvec3(0.0));
    for (std::size_t t = 0; t < low.triangleCount(); ++t) {
        const std::uint32_t* i = &low.indices[3 * t];
        const glm::dvec3 p[3] = {glm::dvec3(low.positions[i[0]]), glm::dvec3(low.positions[i[1]]),
                                 glm::dvec3(low.positions[i[2]])};
        const glm::dvec3 face = glm::cross(p[1] - p[0], p[2] - p[0]);
        const double area2 = glm::length(face);
        if (!(area2 > 0.0) || !std::isfinite(area2)) continue;
        for (int c = 0; c < 3; ++c) {
            const glm::dvec3 e1 = p[(c + 1) % 3] - p[c], e2 = p[(c + 2) % 3] - p[c];
            const double angle = std::atan2(glm::length(glm::cross(e1, e2)), glm::dot(e1, e2));
            sum[groupOf[i[c]]] += angle * face / area2;
        }
    }
    if (low.hasNormals())
        for (std::size_t v = 0; v < n; ++v) normalSum[groupOf[v]] += glm::dvec3(low.normals[v]);
    std::vector<glm::vec3> direction(g);
    for (std::size_t k = 0; k < g; ++k)
        direction[k] = normalizedOr(sum[k], normalizedOr(normalSum[k], glm::vec3(0.0f, 0.0f, 1.0f)));

    const Bounds box = low.bounds();
    const float diagonal = glm::length(box.max - box.min);
    const float limit = options.maxDistanceFraction * diagonal;

    // Sample points: every distinct vertex, then per triangle a barycentric grid without its corners.
    const float spacing = meanEdgeLength(high.mesh());
    std::vector<CageSample> samples;
    for (std::size_t t = 0; t < low.triangleCount(); ++t) {
        const std::uint32_t* i = &low.indices[3 * t];
        const glm::vec3 &a = low.positions[i[0]], &b = low.positions[i[1]], &c = low.positions[i[2]];
        int k = options.samplesPerEdge;
        if (k <= 0) {
            const float longest = std::max({glm::length(b - a), glm::length(c - b), glm::length(a - c)});
            const float ratio = spacing > 0.0f ? longest / spacing : 2.0f;
            k = std::isfinite(ratio) ? static_cast<int>(std::clamp(std::ceil(ratio), 2.0f, 48.0f)) : 2;
        }
        for (int x = 0; x <= k; ++x)
            for (int y = 0; x + y <= k; ++y) {
                if ((x == k) || (y == k) || (x + y == 0)) continue;  // the corners
                const glm::vec3 bary(static_cast<float>(k - x - y) / k, static_cast<float>(x) / k, static_cast<float>(y) / k);
                samples.push_back({static_cast<std::uint32_t>(t), bary});
            }
    }

    // Measure: each a pure function of its point, so any thread count gives the same numbers.
    const Measurer measurer(high, limit);
    std::vector<Measured> atVertex(g), atSample(samples.size());
    std::vector<glm::vec3> sampleDirection(samples.size());
    std::atomic<std::uint64_t> rays{0};
    std::atomic<std::size_t> cappedCount{0};
    tbb::task_arena arena(options.threads > 0 ? options.threads : tbb::task_arena::automatic);
    arena.execute([&] {
        const std::size_t total = g + samples.size();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, total, 256), [&](const tbb::blocked_range<std::size_t>& r) {
            const FlushToZeroScope flushToZero;
            std::uint64_t localRays = 0;
            std::size_t localCapped = 0;
            for (std::size_t s = r.begin(); s != r.end(); ++s) {
                Measured m;
                if (s < g) {
                    m = measurer.measure(low.positions[firstOf[s]], direction[s]);
                    atVertex[s] = m;
                } else {
                    const CageSample& cs = samples[s - g];
                    const std::uint32_t* i = &low.indices[3 * cs.triangle];
                    const glm::vec3 p =
                        cs.b.x * low.positions[i[0]] + cs.b.y * low.positions[i[1]] + cs.b.z * low.positions[i[2]];
                    const glm::dvec3 u = glm::dvec3(cs.b.x * direction[groupOf[i[0]]] + cs.b.y * direction[groupOf[i[1]]] +
                                                    cs.b.z * direction[groupOf[i[2]]]);
                    sampleDirection[s - g] = normalizedOr(u, glm::vec3(0.0f));
                    if (sampleDirection[s - g] != glm::vec3(0.0f)) m = measurer.measure(p, sampleDirection[s - g]);
                    atSample[s - g] = m;
                }
                localRays += static_cast<std::uint64_t>(m.rays);
                localCapped += m.capped ? 1 : 0;
            }
            rays += localRays;
            cappedCount += localCapped;
        });
    });

    // Least offsets meeting every sample, in a fixed order. A sample asks that the cage point above it, projected
    // on its direction u, be at least lambda out: sum_i b_i (d_i . u) o_i >= lambda, linear in the offsets.
    // Offsets only grow, so a constraint met stays met; a short one is met by the least-norm raise
    // (mostly the nearest corner's).
    std::vector<double> offset(g, 0.0);
    for (std::size_t k = 0; k < g; ++k) offset[k] = std::max(0.0f, atVertex[k].lambda);
    for (std::size_t s = 0; s < samples.size(); ++s) {
        const float lambda = atSample[s].lambda;
        if (!(lambda > 0.0f)) continue;
        const std::uint32_t* i = &low.indices[3 * samples[s].triangle];
        double w[3], have = 0.0, norm2 = 0.0;
        for (int c = 0; c < 3; ++c) {
            w[c] = samples[s].b[c] * std::max(0.0, static_cast<double>(glm::dot(direction[groupOf[i[c]]], sampleDirection[s])));
            have += w[c] * offset[groupOf[i[c]]];
            norm2 += w[c] * w[c];
        }
        const double deficit = lambda - have;
        if (deficit <= 0.0 || norm2 < 1e-12) continue;
        // Corners shared within a degenerate triangle are raised once per share: still enough.
        for (int c = 0; c < 3; ++c) offset[groupOf[i[c]]] += deficit * w[c] / norm2;
    }

    std::vector<float> raw(g), final(g);
    for (std::size_t k = 0; k < g; ++k) {
        raw[k] = static_cast<float>(std::min<double>(offset[k], limit));
        final[k] = raw[k] * (1.0f + options.relativeMargin) + options.absoluteMargin * diagonal;
    }

    std::vector<glm::vec3> perVertexDirection(n);
    std::vector<float> perVertexOffset(n), perVertexRaw(n);
    for (std::size_t v = 0; v < n; ++v) {
        perVertexDirection[v] = direction[groupOf[v]];
        perVertexOffset[v] = final[groupOf[v]];
        perVertexRaw[v] = raw[groupOf[v]];
    }
    Mesh cage = offsetCage(low, perVertexDirection, perVertexOffset);

    if (stats) {
        *stats = AutoCageStats{};
        stats->positions = g;
        stats->samples = g + samples.size();
        stats->rays = rays.load();
        stats->capped = cappedCount.load();
        stats->diagonal = diagonal;
        summarise(final, stats->minOffset, stats->medianOffset, stats->maxOffset);
        summarise(raw, stats->minRawOffset, stats->medianRawOffset, stats->maxRawOffset);
        stats->directions = std::move(perVertexDirection);
        stats->rawOffsets = std::move(perVertexRaw);
        stats->offsets = std::move(perVertexOffset);
        stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    }
    return cage;
}

}  // namespace nm::bake
