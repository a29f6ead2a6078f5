#include "geometry/procedural.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <glm/gtc/type_precision.hpp>
#include <tbb/parallel_for.h>

namespace nm::procedural {

namespace {

constexpr double kMajorRadius = 1.0;
constexpr double kTubeRadius = 0.4;
constexpr int kTilesAround = 24;  // brick tiles along u
constexpr int kTilesTube = 8;     // rows along v (even, so the half-tile row offset wraps)
constexpr double kGrooveDepth = 0.030;
constexpr double kBevel = 0.16;     // fraction of a tile the bevel covers
constexpr double kRivetHeight = 0.022;
constexpr double kRivetRadius = 0.20;  // in tile units

using dvec3 = glm::dvec3;

double smoothstep(double e0, double e1, double x) {
    const double t = std::clamp((x - e0) / (e1 - e0), 0.0, 1.0);
    return t * t * (3.0 - 2.0 * t);
}

// Height above the smooth torus: raised tiles with bevelled edges, a domed rivet in each.
double height(double u, double v) {
    const double row = v * kTilesTube;
    const int rowIndex = static_cast<int>(std::floor(row));
    const double shift = (rowIndex & 1) ? 0.5 : 0.0;
    const double a = u * kTilesAround + shift;
    const double fa = a - std::floor(a), fb = row - std::floor(row);
    const double edge = std::min({fa, 1.0 - fa, fb, 1.0 - fb});
    double h = kGrooveDepth * smoothstep(0.0, kBevel, edge);
    const double d = std::hypot(fa - 0.5, fb - 0.5) / kRivetRadius;
    if (d < 1.0) h += kRivetHeight * std::sqrt(1.0 - d * d);
    return h;
}

dvec3 tubeNormal(double u, double v) {
    const double theta = 2.0 * std::numbers::pi * u, phi = 2.0 * std::numbers::pi * v;
    return {std::cos(phi) * std::cos(theta), std::cos(phi) * std::sin(theta), std::sin(phi)};
}

dvec3 smoothPosition(double u, double v) {
    const double theta = 2.0 * std::numbers::pi * u;
    return kMajorRadius * dvec3(std::cos(theta), std::sin(theta), 0.0) + kTubeRadius * tubeNormal(u, v);
}

dvec3 detailedPosition(double u, double v) { return smoothPosition(u, v) + height(u, v) * tubeNormal(u, v); }

dvec3 detailedNormal(double u, double v) {
    // Central differences of the analytic surface; the step is far below a texel.
    constexpr double e = 1e-6;
    const dvec3 du = detailedPosition(u + e, v) - detailedPosition(u - e, v);
    const dvec3 dv = detailedPosition(u, v + e) - detailedPosition(u, v - e);
    const dvec3 n = glm::cross(du, dv);
    const double len = glm::length(n);
    return len > 0.0 ? n / len : tubeNormal(u, v);
}

}  // namespace

glm::vec3 embossedRingPosition(double u, double v) { return glm::vec3(detailedPosition(u, v)); }
glm::vec3 embossedRingNormal(double u, double v) { return glm::vec3(detailedNormal(u, v)); }

EmbossedRing makeEmbossedRing(const EmbossedRingOptions& options) {
    EmbossedRing ring;
    Mesh& mesh = ring.mesh;
    const int nu = std::max(options.segmentsAround, 3), nv = std::max(options.segmentsTube, 3);
    // One extra column and row duplicate the seam vertices with u = 1 and v = 1.
    for (int j = 0; j <= nv; ++j) {
        for (int i = 0; i <= nu; ++i) {
            const double u = static_cast<double>(i) / nu, v = static_cast<double>(j) / nv;
            mesh.positions.emplace_back(smoothPosition(u, v));
            mesh.normals.emplace_back(tubeNormal(u, v));
            mesh.uvs.emplace_back(static_cast<float>(u), static_cast<float>(v));
        }
    }
    auto index = [&](int i, int j) { return static_cast<std::uint32_t>(j * (nu + 1) + i); };
    for (int j = 0; j < nv; ++j) {
        for (int i = 0; i < nu; ++i) {
            // Counter-clockwise seen from outside (d/du x d/dv points outwards).
            mesh.indices.insert(mesh.indices.end(), {index(i, j), index(i + 1, j), index(i + 1, j + 1)});
            mesh.indices.insert(mesh.indices.end(), {index(i, j), index(i + 1, j + 1), index(i, j + 1)});
        }
    }

    Image& map = ring.objectNormalMap;
    map = Image(options.mapWidth, options.mapHeight, 3);
    tbb::parallel_for(0, map.height, [&](int y) {
        const double v = 1.0 - (y + 0.5) / map.height;
        for (int x = 0; x < map.width; ++x) {
            const double u = (x + 0.5) / map.width;
            const dvec3 n = detailedNormal(u, v);
            float* texel = map.at(x, y);
            for (int c = 0; c < 3; ++c) texel[c] = static_cast<float>(n[c] * 0.5 + 0.5);
        }
    });
    return ring;
}

}  // namespace nm::procedural
