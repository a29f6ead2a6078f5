#include "bake/calibrate.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <unordered_map>

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <tbb/blocked_range.h>
#include <tbb/info.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "bake/ray_scene.h"
#include "bake/sampling.h"
#include "bake/uv_raster.h"
#include "core/error.h"

namespace nm::bake {
namespace {

constexpr double kDegrees = 57.29577951308232;
constexpr double kGapDegrees = 90.0;

double seconds(std::chrono::steady_clock::time_point since) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

glm::vec3 normalised(const glm::vec3& v, const glm::vec3& fallback) {
    const float len2 = glm::dot(v, v);
    return len2 > 1e-30f && std::isfinite(len2) ? v / std::sqrt(len2) : fallback;
}

double angleBetween(const glm::vec3& a, const glm::vec3& b) {
    return std::acos(std::clamp(static_cast<double>(glm::dot(a, b)), -1.0, 1.0)) * kDegrees;
}

// What the file stores and the renderer reads back: n*0.5+0.5, clamped, rounded to the format's levels.
glm::vec3 stored(const glm::vec3& v, int levels) {
    glm::vec3 out;
    for (int c = 0; c < 3; ++c) {
        float e = std::clamp(v[c] * 0.5f + 0.5f, 0.0f, 1.0f);
        if (levels > 0) e = std::round(e * static_cast<float>(levels)) / static_cast<float>(levels);
        out[c] = e * 2.0f - 1.0f;
    }
    return out;
}

glm::vec3 background(Space space) { return space == Space::Tangent ? glm::vec3(0, 0, 1) : glm::vec3(0.0f); }

// Texel index i of a repeating map of n texels, wrapped in double first: a huge but finite uv must
// not overflow the conversion to int.
int wrap(double i, int n) {
    const double r = i - n * std::floor(i / n);
    return std::clamp(static_cast<int>(r), 0, n - 1);
}

// Where a probe point lands in the map: its uv and the bilinear taps the renderer reads (repeat wrap).
struct Taps {
    glm::ivec2 texel[4];
    float weight[4];
};

Taps tapsAt(const Mesh& low, std::int32_t triangle, const glm::vec3& b, int width, int height) {
    const std::uint32_t* i = &low.indices[3 * static_cast<std::size_t>(triangle)];
    const glm::vec2 uv = b.x * low.uvs[i[0]] + b.y * low.uvs[i[1]] + b.z * low.uvs[i[2]];
    const double x = static_cast<double>(uv.x) * width - 0.5, y = (1.0 - static_cast<double>(uv.y)) * height - 0.5;
    const double x0 = std::floor(x), y0 = std::floor(y);
    const float fx = static_cast<float>(x - x0), fy = static_cast<float>(y - y0);
    Taps t;
    for (int k = 0; k < 4; ++k) {
        const int dx = k & 1, dy = k >> 1;
        t.texel[k] = {wrap(x0 + dx, width), wrap(y0 + dy, height)};
        t.weight[k] = (dx ? fx : 1.0f - fx) * (dy ? fy : 1.0f - fy);
    }
    return t;
}

// The renderer's per-pixel frame (tangent-space.frag, PER_PIXEL_TBN) applied to a map normal: N and T
// as interpolated for the MikkTSpace decode (MIKKTSPACE), renormalised for nmkit's.
glm::vec3 shownNormal(const Mesh& low, std::int32_t triangle, const glm::vec3& b, const glm::vec3& mapNormal, Space space,
                      TangentConvention tangents) {
    const glm::vec3 m = normalised(mapNormal, glm::vec3(0.0f));
    if (space == Space::Object) return m;
    TangentBasis f = mikkTSpaceBasis(low, &low.indices[3 * static_cast<std::size_t>(triangle)], b);
    if (tangents == TangentConvention::Nmkit) {
        f.normal = normalised(f.normal, glm::vec3(0, 0, 1));
        f.tangent = normalised(f.tangent, glm::vec3(1, 0, 0));
        f.bitangent = f.sign * glm::cross(f.normal, f.tangent);
    }
    return normalised(m.x * f.tangent + m.y * f.bitangent + m.z * f.normal, glm::vec3(0.0f));
}

AssetError summarise(std::vector<double>& angles, std::size_t gaps) {
    AssetError e;
    e.points = angles.size();
    if (angles.empty()) return e;
    double sum = 0.0, sum2 = 0.0;
    for (double a : angles) {
        sum += a;
        sum2 += a * a;
    }
    const double n = static_cast<double>(angles.size());
    e.meanDegrees = sum / n;
    const double variance = std::max(0.0, sum2 / n - e.meanDegrees * e.meanDegrees);
    e.upperDegrees = e.meanDegrees + 1.96 * std::sqrt(variance / n);
    std::sort(angles.begin(), angles.end());
    e.p95Degrees = angles[std::min(angles.size() - 1, angles.size() * 95 / 100)];
    e.gapFraction = static_cast<double>(gaps) / n;
    return e;
}

// The error of a map given as a texel lookup (true: a value; false: background).
template <class Fetch>
AssetError measureWith(const Mesh& low, const ErrorProbe& probe, int width, int height, Space space,
                       TangentConvention tangents, int levels, const Fetch& fetch) {
    std::vector<double> angles(probe.truth.size());
    std::size_t gaps = 0;
    for (std::size_t p = 0; p < probe.truth.size(); ++p) {
        if (probe.lowTriangle[p] < 0) {
            angles[p] = kGapDegrees;
            ++gaps;
            continue;
        }
        const Taps taps = tapsAt(low, probe.lowTriangle[p], probe.lowBarycentrics[p], width, height);
        glm::vec3 sum(0.0f);
        for (int k = 0; k < 4; ++k) {
            glm::vec3 v;
            if (!fetch(taps.texel[k], v)) v = background(space);
            sum += taps.weight[k] * stored(v, levels);
        }
        const glm::vec3 shown = shownNormal(low, probe.lowTriangle[p], probe.lowBarycentrics[p], sum, space, tangents);
        angles[p] = glm::dot(shown, shown) > 0.5f ? angleBetween(shown, probe.truth[p]) : kGapDegrees;
    }
    return summarise(angles, gaps);
}

std::uint64_t gpuBytes(std::size_t triangles, std::size_t vertices, int size, const BakeOptions& s) {
    // Position, normal, tangent (with sign) and uv in float: 48 bytes a vertex; 32-bit indices.
    const std::uint64_t mesh = 48ull * vertices + 12ull * triangles;
    const std::uint64_t texels = static_cast<std::uint64_t>(size) * static_cast<std::uint64_t>(size);
    std::uint64_t perTexel = 4;                  // RGBA8 normal map (GPUs pad RGB8)
    if (s.occlusionRays > 0) perTexel += 1;      // R8 occlusion
    if (s.bentRays > 0) perTexel += 4;           // RGBA8 bent normals
    return mesh + perTexel * texels * 4 / 3;     // with the mip chain
}

std::string megabytes(std::uint64_t bytes) { return fmt::format("{:.2f} MB", static_cast<double>(bytes) / 1e6); }

std::string describe(const Candidate& c) {
    return fmt::format("{} triangles, {}^2, {} sample{}/texel", c.triangles, c.size, c.samples, c.samples == 1 ? "" : "s");
}

// One low-poly mesh at one map size: its raster, the probe's taps and the texels they need.
struct SizedLayout {
    UvRaster raster;
    std::vector<glm::ivec2> texels;  // taps and, for taps outside every chart, their 8-neighbours
    std::unordered_map<std::uint64_t, std::size_t> index;  // texel -> position in `texels`
    std::uint64_t coveredTexels = 0;
};

std::uint64_t key(glm::ivec2 t) { return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(t.y)) << 32) | static_cast<std::uint32_t>(t.x); }

SizedLayout layoutFor(const Mesh& low, const ErrorProbe& probe, int size, bool conservative) {
    SizedLayout layout;
    layout.raster = rasterizeUvs(low, size, size, conservative);
    for (const TexelOwner& o : layout.raster.owners) layout.coveredTexels += o.triangle >= 0;
    auto add = [&](glm::ivec2 t) {
        if (layout.index.emplace(key(t), layout.texels.size()).second) layout.texels.push_back(t);
    };
    for (std::size_t p = 0; p < probe.truth.size(); ++p) {
        if (probe.lowTriangle[p] < 0) continue;
        const Taps taps = tapsAt(low, probe.lowTriangle[p], probe.lowBarycentrics[p], size, size);
        for (const glm::ivec2& t : taps.texel) {
            add(t);
            // Uncovered taps take their value from dilation, so their neighbours are baked too. (A covered
            // texel all of whose samples are invalid is dilated by the full bake too; that rare case is
            // read as background here.)
            if (layout.raster.at(t.x, t.y).triangle >= 0) continue;
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const glm::ivec2 n(t.x + dx, t.y + dy);
                    if ((dx || dy) && n.x >= 0 && n.y >= 0 && n.x < size && n.y < size) add(n);
                }
        }
    }
    return layout;
}

// A sparse bake's value at a texel as the full bake leaves it: baked, or the first dilation ring (the mean
// of the baked 8-neighbours, renormalised, exactly as dilate() computes it), else background.
bool sparseFetch(const SizedLayout& layout, const Maps& maps, int dilatePasses, glm::ivec2 t, glm::vec3& out) {
    const auto it = layout.index.find(key(t));
    if (it == layout.index.end()) return false;
    if (maps.coverage[it->second] == 1) {
        const float* v = maps.normals.at(static_cast<int>(it->second), 0);
        out = {v[0], v[1], v[2]};
        return true;
    }
    if (dilatePasses < 1) return false;
    glm::vec3 sum(0.0f), first(0.0f);
    int count = 0;
    for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
            if (!dx && !dy) continue;
            const auto n = layout.index.find(key({t.x + dx, t.y + dy}));
            if (n == layout.index.end() || maps.coverage[n->second] != 1) continue;
            const float* v = maps.normals.at(static_cast<int>(n->second), 0);
            if (count++ == 0) first = {v[0], v[1], v[2]};
            sum += glm::vec3(v[0], v[1], v[2]);
        }
    if (count == 0) return false;
    const float len = glm::length(sum);
    out = len > 1e-12f ? sum / len : first;
    return true;
}

}  // namespace

std::vector<glm::vec3> sampleSurface(const Mesh& high, int count, std::uint32_t seed, std::vector<glm::vec3>* normals) {
    if (!high.hasNormals()) throw Error("sampleSurface: the mesh has no normals");
    std::vector<double> cdf(high.triangleCount());
    double total = 0.0;
    for (std::size_t t = 0; t < cdf.size(); ++t) {
        const std::uint32_t* i = &high.indices[3 * t];
        total += 0.5 * glm::length(glm::cross(high.positions[i[1]] - high.positions[i[0]], high.positions[i[2]] - high.positions[i[0]]));
        cdf[t] = total;
    }
    if (!(total > 0.0)) throw Error("sampleSurface: the mesh has no area");
    std::vector<glm::vec3> points;
    if (normals) normals->clear();
    for (int k = 0; k < count; ++k) {
        const std::uint32_t h = hash32(static_cast<std::uint32_t>(k) * 0x9E3779B1U + hash32(seed));
        // Stratified over the area: point k lies in the k-th of `count` equal shares.
        const double pick = (k + unitFloat(h)) / count * total;
        const std::size_t t = std::min<std::size_t>(cdf.size() - 1, std::lower_bound(cdf.begin(), cdf.end(), pick) - cdf.begin());
        const float r1 = std::sqrt(unitFloat(hash32(h ^ 0x68bc21ebU))), r2 = unitFloat(hash32(h ^ 0x02e5be93U));
        const glm::vec3 b(1.0f - r1, r1 * (1.0f - r2), r1 * r2);
        const std::uint32_t* i = &high.indices[3 * t];
        points.push_back(b.x * high.positions[i[0]] + b.y * high.positions[i[1]] + b.z * high.positions[i[2]]);
        if (normals) {
            const glm::vec3& p0 = high.positions[i[0]];
            const glm::vec3 face = normalised(glm::cross(high.positions[i[1]] - p0, high.positions[i[2]] - p0), glm::vec3(0, 0, 1));
            normals->push_back(normalised(b.x * high.normals[i[0]] + b.y * high.normals[i[1]] + b.z * high.normals[i[2]], face));
        }
    }
    return points;
}

ErrorProbe probeLowPoly(const Mesh& high, const Mesh& low, const AssetErrorOptions& options) {
    std::vector<glm::vec3> normals;
    const std::vector<glm::vec3> points = sampleSurface(high, options.points, options.seed, &normals);
    const Bounds b = high.bounds();
    const float maxOffset = options.maxOffset > 0.0f ? options.maxOffset : 0.02f * glm::length(b.max - b.min);
    const RayScene scene(low);
    ErrorProbe probe;
    probe.truth = normals;
    probe.lowTriangle.assign(points.size(), -1);
    probe.lowBarycentrics.assign(points.size(), glm::vec3(0.0f));
    // The nearest low-poly surface facing the same way as the high-poly one (a viewer who sees p sees a
    // front face there); surfaces facing away are walked past.
    auto faceNormal = [&](std::uint32_t t) {
        const std::uint32_t* i = &low.indices[3 * t];
        return glm::cross(low.positions[i[1]] - low.positions[i[0]], low.positions[i[2]] - low.positions[i[0]]);
    };
    const float step = 1e-6f * scene.extent();
    auto nearestFacing = [&](const glm::vec3& origin, const glm::vec3& dir, const glm::vec3& normal, float tfar, RayScene::Hit* hit) {
        float tnear = 0.0f;
        for (int layer = 0; layer < 16; ++layer) {
            if (!scene.intersect(origin, dir, tnear, tfar, hit)) return false;
            if (glm::dot(faceNormal(hit->triangle), normal) > 0.0f) return true;
            tnear = hit->t + std::max(step, hit->t * 1e-6f);
        }
        return false;
    };
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, points.size(), 256), [&](const tbb::blocked_range<std::size_t>& r) {
        const FlushToZeroScope flushToZero;
        for (std::size_t p = r.begin(); p != r.end(); ++p) {
            RayScene::Hit front, back;
            const bool f = nearestFacing(points[p], normals[p], normals[p], maxOffset, &front);
            const bool k = nearestFacing(points[p], -normals[p], normals[p], f ? front.t : maxOffset, &back);
            const RayScene::Hit* best = k ? &back : (f ? &front : nullptr);
            if (!best) continue;
            probe.lowTriangle[p] = static_cast<std::int32_t>(best->triangle);
            probe.lowBarycentrics[p] = best->barycentrics;
        }
    });
    return probe;
}

AssetError measureAssetError(const Mesh& low, const ErrorProbe& probe, const Maps& maps, Space space,
                             TangentConvention tangents, int levels) {
    return measureWith(low, probe, maps.width, maps.height, space, tangents, levels, [&](glm::ivec2 t, glm::vec3& out) {
        if (!maps.coverage[static_cast<std::size_t>(t.y) * maps.width + t.x]) return false;
        const float* v = maps.normals.at(t.x, t.y);
        out = {v[0], v[1], v[2]};
        return true;
    });
}

std::string Calibration::json() const {
    auto candidate = [](const Candidate& c) {
        return nlohmann::ordered_json{{"triangles", c.triangles},
                                      {"size", c.size},
                                      {"samples", c.samples},
                                      {"mean_degrees", c.error.meanDegrees},
                                      {"upper_degrees", c.error.upperDegrees},
                                      {"p95_degrees", c.error.p95Degrees},
                                      {"gap_fraction", c.error.gapFraction},
                                      {"gpu_bytes", c.gpuBytes},
                                      {"bake_rays", c.bakeRays},
                                      {"seconds", c.seconds}};
    };
    nlohmann::ordered_json out{{"reached", reached}, {"chosen", candidate(chosen)}, {"candidates", nlohmann::ordered_json::array()}};
    for (const Candidate& c : candidates) out["candidates"].push_back(candidate(c));
    out["rays"] = chosenRays;
    out["rays_reached"] = raysReached;
    out["ray_candidates"] = nlohmann::ordered_json::array();
    for (const RayCandidate& r : rayCandidates)
        out["ray_candidates"].push_back(
            {{"rays", r.rays}, {"occlusion_rmse", r.occlusionRmse}, {"bent_mean_degrees", r.bentMeanDegrees}, {"bake_rays", r.bakeRays}});
    // The decision line, without its newline.
    const std::size_t lastLine = report.find_last_of('\n', report.size() >= 2 ? report.size() - 2 : 0);
    std::string why = report.substr(lastLine == std::string::npos ? 0 : lastLine + 1);
    while (!why.empty() && why.back() == '\n') why.pop_back();
    out["why"] = why;
    out["seconds"] = seconds;
    if (finalCheck) {
        out["final_mean_degrees"] = finalCheck->meanDegrees;
        out["final_p95_degrees"] = finalCheck->p95Degrees;
    }
    return out.dump();
}

AssetError checkFinishedAsset(const PreparedHigh& high, const Mesh& low, const Maps& maps, Space space,
                              TangentConvention tangents, int quantisationLevels) {
    AssetErrorOptions check;
    check.seed = 2;  // the calibration's points have seed 1
    check.points = 16384;
    check.quantisationLevels = quantisationLevels;
    return measureAssetError(low, probeLowPoly(high.mesh(), low, check), maps, space, tangents, quantisationLevels);
}

namespace {

// One calibration run: the candidate layouts it has made, their error probes, and the one sized layout
// it keeps at a time.
class Calibrator {
public:
    Calibrator(const PreparedHigh& high, const LowPolyMaker& makeLow, const BakeOptions& settings, const CalibrationOptions& options)
        : high_(high), makeLow_(makeLow), settings_(settings), options_(options) {}

    Calibration run() {
        const auto start = std::chrono::steady_clock::now();
        checkOptions();
        Calibration result;
        const std::vector<Pending> pending = cheapestFirst();
        result.report = fmt::format(
            "calibration: {} points on the high-poly surface; error = angle between its normal and the asset's "
            "(bilinear map, {}), target {:.3g} deg on the 95% upper bound of the mean\n",
            options_.error.points,
            options_.error.quantisationLevels == 255 ? "8-bit" : options_.error.quantisationLevels == 65535 ? "16-bit" : "float",
            options_.targetDegrees);
        measureUntilReached(pending, result);
        const Candidate& c = result.chosen;
        std::string decision =
            result.reached
                ? fmt::format("chose {}: the cheapest of {} candidates (least GPU memory, {}, then fewest bake rays) whose error "
                              "bound {:.3f} deg is under {:.3g} deg",
                              describe(c), pending.size(), megabytes(c.gpuBytes), c.error.upperDegrees, options_.targetDegrees)
                : fmt::format("target {:.3g} deg NOT reached by any of the {} candidates; chose the lowest error: {} ({:.3f} deg, "
                              "bound {:.3f}, {} GPU)",
                              options_.targetDegrees, pending.size(), describe(c), c.error.meanDegrees, c.error.upperDegrees,
                              megabytes(c.gpuBytes));
        if (wantRays()) decision += chooseRays(result);
        result.seconds = seconds(start);
        result.report += decision + fmt::format(" (calibration {:.2f} s)\n", result.seconds);
        return result;
    }

private:
    struct Pending {
        std::size_t budget;
        Candidate c;
    };

    bool wantRays() const { return options_.chooseRays && (settings_.occlusionRays > 0 || settings_.bentRays > 0); }

    void checkOptions() const {
        if (!(options_.targetDegrees > 0.0) || !std::isfinite(options_.targetDegrees))
            throw Error(fmt::format("--target-error: {} degrees is not a positive number", options_.targetDegrees));
        if (options_.sizes.empty() || options_.samples.empty()) throw Error("calibration: no candidate map sizes or sample counts");
        if (wantRays() && (options_.rays.empty() || !(options_.targetOcclusionRmse > 0.0)))
            throw Error("calibration: occlusion rays need candidate counts and a positive --target-occlusion-error");
    }

    std::shared_ptr<const Mesh> lowFor(std::size_t budget, int size) {
        auto& slot = lows_[{budget, size}];
        if (!slot) {
            slot = makeLow_(budget, size);
            if (!slot || !slot->hasUvs()) throw Error("calibration: the low-poly mesh has no uvs");
        }
        return slot;
    }

    const ErrorProbe& probeFor(const Mesh& low) {
        auto probe = probes_.find(&low);
        if (probe == probes_.end()) probe = probes_.emplace(&low, probeLowPoly(high_.mesh(), low, options_.error)).first;
        return probe->second;
    }

    // One layout at a time: a 2048^2 raster is 80 MB, and a candidate's sample counts come one after another.
    const SizedLayout& layoutOf(const Mesh& low, const ErrorProbe& probe, int size) {
        if (layoutKey_ != std::make_pair(&low, size)) {
            layout_ = layoutFor(low, probe, size, settings_.conservative);
            layoutKey_ = {&low, size};
        }
        return layout_;
    }

    // Every budget x size x samples, cheapest first: GPU bytes, then bake rays (more samples cost more
    // rays at the same layout). The cost of a budget comes from its mesh at the first size: a layout
    // packed for another size may split a few more seam vertices, which the estimate ignores.
    std::vector<Pending> cheapestFirst() {
        const std::vector<std::size_t> budgets = options_.triangles.empty() ? std::vector<std::size_t>{0} : options_.triangles;
        std::vector<Pending> pending;
        for (std::size_t budget : budgets) {
            const auto first = lowFor(budget, options_.sizes.front());
            for (int size : options_.sizes)
                for (int samples : options_.samples) {
                    Candidate c;
                    c.budget = budget;
                    c.triangles = first->triangleCount();
                    c.size = size;
                    c.samples = samples;
                    c.gpuBytes = gpuBytes(first->triangleCount(), first->vertexCount(), size, settings_);
                    pending.push_back({budget, c});
                }
        }
        std::stable_sort(pending.begin(), pending.end(), [](const Pending& a, const Pending& b) {
            if (a.c.gpuBytes != b.c.gpuBytes) return a.c.gpuBytes < b.c.gpuBytes;
            if (a.c.triangles != b.c.triangles) return a.c.triangles < b.c.triangles;
            if (a.c.size != b.c.size) return a.c.size < b.c.size;
            return a.c.samples < b.c.samples;
        });
        return pending;
    }

    // Sparse bakes of the candidates in order until one's error bound is under the target; without one,
    // the lowest error.
    void measureUntilReached(const std::vector<Pending>& pending, Calibration& result) {
        std::size_t best = 0;
        std::shared_ptr<const Mesh> bestLow;
        for (const Pending& p : pending) {
            const auto t0 = std::chrono::steady_clock::now();
            Candidate c = p.c;
            const std::shared_ptr<const Mesh> low = lowFor(p.budget, c.size);
            const ErrorProbe& probe = probeFor(*low);
            const SizedLayout& sized = layoutOf(*low, probe, c.size);
            BakeOptions s = settings_;
            s.width = s.height = c.size;
            s.samples = c.samples;
            s.sampleOffsets.clear();
            s.occlusionRays = s.bentRays = 0;
            s.displacement = false;
            s.progress = nullptr;
            const Maps maps = bakeTexels(*low, high_, s, sized.raster, sized.texels);
            c.error = measureWith(*low, probe, c.size, c.size, s.space, s.tangents, options_.error.quantisationLevels,
                                  [&](glm::ivec2 t, glm::vec3& out) { return sparseFetch(sized, maps, s.dilate, t, out); });
            c.bakeRays = sized.coveredTexels * static_cast<std::uint64_t>(c.samples) * 2;
            c.seconds = seconds(t0);
            result.candidates.push_back(c);
            result.report += fmt::format("  {:<40} mean {:6.3f} deg (upper {:6.3f}, p95 {:6.2f}, gaps {:4.1f}%)  GPU {:>9}  bake {:>6.1f} M rays  {:5.0f} ms\n",
                                         describe(c), c.error.meanDegrees, c.error.upperDegrees, c.error.p95Degrees,
                                         100.0 * c.error.gapFraction, megabytes(c.gpuBytes), static_cast<double>(c.bakeRays) / 1e6,
                                         c.seconds * 1e3);
            if (result.candidates.size() == 1 || c.error.upperDegrees < result.candidates[best].error.upperDegrees) {
                best = result.candidates.size() - 1;
                bestLow = low;
            }
            if (c.error.upperDegrees < options_.targetDegrees) {
                result.reached = true;
                best = result.candidates.size() - 1;
                bestLow = low;
                break;
            }
        }
        result.chosen = result.candidates[best];
        result.chosenLow = bestLow;
    }

    // The chosen layout's texels under the first probe points: occlusion and bent normals are per texel,
    // so these equal the full bake's.
    std::vector<glm::ivec2> rayTexels(const Mesh& low, const ErrorProbe& probe, const SizedLayout& layout, int size) const {
        std::vector<glm::ivec2> texels;
        std::unordered_map<std::uint64_t, bool> seen;
        for (std::size_t p = 0; p < probe.truth.size() && static_cast<int>(texels.size()) < options_.rayTexels; ++p) {
            if (probe.lowTriangle[p] < 0) continue;
            const Taps taps = tapsAt(low, probe.lowTriangle[p], probe.lowBarycentrics[p], size, size);
            const glm::ivec2 t = taps.texel[0];
            if (layout.raster.at(t.x, t.y).triangle >= 0 && seen.emplace(key(t), true).second) texels.push_back(t);
        }
        return texels;
    }

    // Each candidate ray count against a reference of many more rays, fewest first; the decision's tail.
    std::string chooseRays(Calibration& result) {
        const Candidate& c = result.chosen;
        const Mesh& low = *result.chosenLow;
        const ErrorProbe& probe = probes_.at(result.chosenLow.get());
        const SizedLayout& chosenLayout = layoutOf(low, probe, c.size);
        const std::vector<glm::ivec2> texels = rayTexels(low, probe, chosenLayout, c.size);
        auto bakeWith = [&](int rays) {
            BakeOptions s = settings_;
            s.width = s.height = c.size;
            s.samples = c.samples;
            s.sampleOffsets.clear();
            s.occlusionRays = settings_.occlusionRays > 0 ? rays : 0;
            s.bentRays = settings_.bentRays > 0 ? rays : 0;
            s.displacement = false;
            s.progress = nullptr;
            return bakeTexels(low, high_, s, chosenLayout.raster, texels);
        };
        const Maps reference = bakeWith(options_.referenceRays);
        result.chosenRays = options_.rays.back();
        result.raysReached = false;
        std::string rayLines;
        for (int rays : options_.rays) {
            const RayCandidate r = compareRays(bakeWith(rays), reference, texels.size(), rays, chosenLayout.coveredTexels);
            result.rayCandidates.push_back(r);
            rayLines += fmt::format("  {:>5} rays: occlusion RMSE {:.4f}, bent normals {:.3f} deg (vs {} rays, {} texels), bake {:.1f} M rays\n",
                                    rays, r.occlusionRmse, r.bentMeanDegrees, options_.referenceRays, r.texels,
                                    static_cast<double>(r.bakeRays) / 1e6);
            const bool occlusionOk = settings_.occlusionRays == 0 || r.occlusionRmse < options_.targetOcclusionRmse;
            const bool bentOk = settings_.bentRays == 0 || r.bentMeanDegrees < options_.targetDegrees;
            if (occlusionOk && bentOk) {
                result.chosenRays = rays;
                result.raysReached = true;
                break;
            }
        }
        result.report += rayLines;
        const std::string goal = fmt::format("{}{}{}", settings_.occlusionRays > 0 ? fmt::format("occlusion RMSE < {:.3g}", options_.targetOcclusionRmse) : "",
                                             settings_.occlusionRays > 0 && settings_.bentRays > 0 ? " and " : "",
                                             settings_.bentRays > 0 ? fmt::format("bent normals < {:.3g} deg", options_.targetDegrees) : "");
        return result.raysReached ? fmt::format("; {} rays, the fewest with {}", result.chosenRays, goal)
                                  : fmt::format("; {} rays: NO candidate count reached {}", result.chosenRays, goal);
    }

    // Occlusion RMSE and bent-normal mean angle of `maps` against `reference` over their common texels.
    static RayCandidate compareRays(const Maps& maps, const Maps& reference, std::size_t texels, int rays, std::uint64_t coveredTexels) {
        RayCandidate r;
        r.rays = rays;
        r.bakeRays = coveredTexels * static_cast<std::uint64_t>(rays);  // one shared hemisphere pass a texel
        double se = 0.0, angle = 0.0;
        std::size_t n = 0;
        for (std::size_t i = 0; i < texels; ++i) {
            if (maps.coverage[i] != 1 || reference.coverage[i] != 1) continue;
            ++n;
            if (!maps.occlusion.empty()) {
                const double d = static_cast<double>(*maps.occlusion.at(static_cast<int>(i), 0)) - *reference.occlusion.at(static_cast<int>(i), 0);
                se += d * d;
            }
            if (!maps.bentNormals.empty()) {
                const float* a = maps.bentNormals.at(static_cast<int>(i), 0);
                const float* b = reference.bentNormals.at(static_cast<int>(i), 0);
                angle += angleBetween(normalised({a[0], a[1], a[2]}, glm::vec3(0, 0, 1)), normalised({b[0], b[1], b[2]}, glm::vec3(0, 0, 1)));
            }
        }
        if (n == 0) throw Error("calibration: no texel for the occlusion calibration");
        r.occlusionRmse = std::sqrt(se / static_cast<double>(n));
        r.bentMeanDegrees = angle / static_cast<double>(n);
        r.texels = n;
        return r;
    }

    const PreparedHigh& high_;
    const LowPolyMaker& makeLow_;
    const BakeOptions& settings_;
    const CalibrationOptions& options_;
    std::map<std::pair<std::size_t, int>, std::shared_ptr<const Mesh>> lows_;
    std::map<const Mesh*, ErrorProbe> probes_;
    std::pair<const Mesh*, int> layoutKey_{nullptr, 0};
    SizedLayout layout_;
};

}  // namespace

Calibration calibrate(const PreparedHigh& high, const LowPolyMaker& makeLow, const BakeOptions& settings,
                      const CalibrationOptions& options) {
    // Every parallel loop of the calibration (probes, sparse bakes) honours settings.threads.
    tbb::task_arena arena(settings.threads > 0 ? settings.threads : tbb::info::default_concurrency());
    return arena.execute([&] { return Calibrator(high, makeLow, settings, options).run(); });
}

}  // namespace nm::bake
