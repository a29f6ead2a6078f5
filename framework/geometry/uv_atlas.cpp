// The uv atlas (geometry/uv_atlas.h): the stages are in uv_atlas_charts.cpp and uv_atlas_pack.cpp
// (uv_atlas_stages.h); here the density search, the output mesh and the quality measures.
#include "geometry/uv_atlas.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <unordered_map>

#include "core/error.h"
#include "core/union_find.h"
#include "geometry/uv_atlas_stages.h"

namespace nm {

using atlas::Placement;
using atlas::Stretch;
using atlas::triangleStretch;

AtlasQuality measureAtlas(const Mesh& mesh, int size) {
    AtlasQuality q;
    if (!mesh.hasUvs() || mesh.triangleCount() == 0) return q;
    UnionFind uf(mesh.vertexCount());
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        uf.join(mesh.indices[3 * t], mesh.indices[3 * t + 1]);
        uf.join(mesh.indices[3 * t], mesh.indices[3 * t + 2]);
    }
    std::vector<std::uint8_t> root(mesh.vertexCount(), 0);
    for (std::uint32_t i : mesh.indices) root[uf.find(i)] = 1;
    q.charts = static_cast<std::size_t>(std::count(root.begin(), root.end(), 1));

    std::vector<std::uint8_t> covered(static_cast<std::size_t>(size) * size, 0);
    double surface = 0.0, uvTotal = 0.0, l2 = 0.0, angle = 0.0;
    std::vector<double> uvAreas(mesh.triangleCount()), surfaceAreas(mesh.triangleCount());
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* i = &mesh.indices[3 * t];
        const glm::dvec2 uv[3] = {glm::dvec2(mesh.uvs[i[0]]) * double(size), glm::dvec2(mesh.uvs[i[1]]) * double(size),
                                  glm::dvec2(mesh.uvs[i[2]]) * double(size)};
        // Texel centres inside the triangle (either orientation), as a baker would fill them.
        const double a2 = (uv[1].x - uv[0].x) * (uv[2].y - uv[0].y) - (uv[2].x - uv[0].x) * (uv[1].y - uv[0].y);
        if (a2 != 0.0) {
            const int x0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].x, uv[1].x, uv[2].x}))));
            const int x1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({uv[0].x, uv[1].x, uv[2].x}))));
            const int y0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].y, uv[1].y, uv[2].y}))));
            const int y1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({uv[0].y, uv[1].y, uv[2].y}))));
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x) {
                    const glm::dvec2 p(x + 0.5, y + 0.5);
                    double w[3];
                    for (int k = 0; k < 3; ++k) {
                        const glm::dvec2 a = uv[(k + 1) % 3], b = uv[(k + 2) % 3];
                        w[k] = ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)) / a2;
                    }
                    if (w[0] >= 0 && w[1] >= 0 && w[2] >= 0) covered[static_cast<std::size_t>(y) * size + x] = 1;
                }
        }
        const Stretch s = triangleStretch(mesh.positions[i[0]], mesh.positions[i[1]], mesh.positions[i[2]],
                                          glm::dvec2(mesh.uvs[i[0]]), glm::dvec2(mesh.uvs[i[1]]),
                                          glm::dvec2(mesh.uvs[i[2]]));
        const double area = 0.5 * glm::length(glm::cross(glm::dvec3(mesh.positions[i[1]] - mesh.positions[i[0]]),
                                                         glm::dvec3(mesh.positions[i[2]] - mesh.positions[i[0]])));
        surfaceAreas[t] = area;
        uvAreas[t] = std::abs(s.uvArea);
        if (area == 0.0 || s.uvArea == 0.0) continue;
        surface += area;
        uvTotal += std::abs(s.uvArea);
        l2 += area * 0.5 * (s.gammaMax2 + s.gammaMin2);
        angle += area * std::sqrt(s.gammaMax2 / std::max(s.gammaMin2, 1e-300));
    }
    q.utilisation = static_cast<double>(std::count(covered.begin(), covered.end(), 1)) / covered.size();
    if (surface > 0.0 && uvTotal > 0.0) {
        q.l2Stretch = std::sqrt(l2 / surface) * std::sqrt(uvTotal / surface);
        q.angleDistortion = angle / surface;
        double areaDist = 0.0;
        for (std::size_t t = 0; t < mesh.triangleCount(); ++t)
            if (surfaceAreas[t] > 0.0 && uvAreas[t] > 0.0)
                areaDist += surfaceAreas[t] * std::abs(std::log((uvAreas[t] / uvTotal) / (surfaceAreas[t] / surface)));
        q.areaDistortion = areaDist / surface;
    }
    return q;
}

std::size_t UvCharts::count() const { return charts ? charts->size() : 0; }

namespace {

void validatePacking(const UnwrapOptions& options) {
    if (options.size < 16 || options.size > 16384)
        throw Error(fmt::format("unwrap: size {} is outside 16..16384", options.size));
    if (options.padding < 0 || options.padding > options.size / 8)
        throw Error(fmt::format("unwrap: padding {} is outside 0..{}", options.padding, options.size / 8));
}

UnwrapResult packFlattened(const Mesh& mesh, const std::vector<UvChart>& charts, const UnwrapOptions& options) {
    // Largest uniform texel density at which everything still packs (bisection on the fill).
    double surface = 0.0;
    for (const UvChart& c : charts) surface += c.area;
    const double fullScale = options.size / std::sqrt(surface);
    std::vector<Placement> placements, trial;
    auto packAt = [&](double fill) {
        return atlas::packAtScale(charts, fullScale * std::sqrt(fill), options.size, options.padding, trial);
    };
    double lo = 0.0, hi = 1.0;
    for (double fill = 0.9; fill > 1e-5; fill *= 0.7) {
        if (packAt(fill)) {
            lo = fill;
            placements = trial;
            break;
        }
        hi = fill;
    }
    if (placements.empty())
        throw Error(fmt::format("unwrap: the {} charts do not fit at {}^2 with padding {}", charts.size(),
                                options.size, options.padding));
    while (hi - lo > 0.004) {
        const double mid = 0.5 * (lo + hi);
        if (packAt(mid)) {
            lo = mid;
            placements = trial;
        } else {
            hi = mid;
        }
    }
    // Greedy packing is not monotonic in the scale: a slightly larger fill can still fit.
    for (double step : {0.01, 0.02, 0.03})
        if (packAt(lo + step)) {
            lo += step;
            placements = trial;
        }

    // One output vertex per (chart, input vertex); triangles keep their order.
    UnwrapResult result;
    result.chartOfTriangle.resize(mesh.triangleCount());
    Mesh& out = result.mesh;
    out.indices.resize(mesh.indices.size());
    for (std::size_t ci = 0; ci < charts.size(); ++ci) {
        const UvChart& chart = charts[ci];
        const Placement& p = placements[ci];
        std::unordered_map<std::uint32_t, std::uint32_t> made;
        for (std::size_t i = 0; i < chart.faces.size(); ++i) {
            const int f = chart.faces[i];
            result.chartOfTriangle[f] = static_cast<std::uint32_t>(ci);
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t source = mesh.indices[3 * f + k];
                auto [it, inserted] = made.emplace(source, static_cast<std::uint32_t>(out.positions.size()));
                if (inserted) {
                    glm::dvec2 q = chart.uv[chart.corners[i][k]] * p.scale + p.offset;
                    int h = p.h0, w = p.w0;
                    for (int r = 0; r < p.rotation; ++r) {
                        q = atlas::rotate90(q, h);
                        std::swap(w, h);
                    }
                    const glm::dvec2 uv = (q + glm::dvec2(p.x, p.y)) / static_cast<double>(options.size);
                    out.positions.push_back(mesh.positions[source]);
                    if (mesh.hasNormals()) out.normals.push_back(mesh.normals[source]);
                    out.uvs.push_back(glm::clamp(glm::vec2(uv), glm::vec2(0.0f), glm::vec2(1.0f)));
                }
                out.indices[3 * f + k] = it->second;
            }
        }
    }
    validate(out, "unwrap output");
    result.quality = measureAtlas(out, options.size);
    result.quality.charts = charts.size();
    return result;
}

}  // namespace

UvCharts chartMesh(const Mesh& mesh, const UnwrapOptions& options) {
    validate(mesh, "unwrap input");
    UvCharts out;
    out.mesh = mesh;
    out.charts = std::make_shared<const std::vector<UvChart>>(atlas::computeCharts(mesh, options));
    return out;
}

UnwrapResult packCharts(const UvCharts& charts, const UnwrapOptions& options) {
    validatePacking(options);
    if (!charts.charts) throw Error("unwrap: packCharts needs charts from chartMesh");
    return packFlattened(charts.mesh, *charts.charts, options);
}

UnwrapResult unwrap(const Mesh& mesh, const UnwrapOptions& options) {
    validate(mesh, "unwrap input");
    validatePacking(options);
    return packFlattened(mesh, atlas::computeCharts(mesh, options), options);
}

}  // namespace nm
