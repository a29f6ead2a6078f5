#pragma once
// The uv atlas's stages (geometry/uv_atlas.h is the interface), as xatlas separates them:
//   uv_atlas_charts.cpp   topology, charts grown by normal cone, flattened (LSCM), cut until usable,
//                         small charts merged, each aligned to its bounding box
//   uv_atlas_pack.cpp     charts as texel masks packed first-fit into the map at one texel density
//   uv_atlas.cpp          the density search, the output mesh and its quality
#include <array>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "geometry/uv_atlas.h"

namespace nm {

// One flattened chart.
struct UvChart {
    std::vector<int> faces;
    std::vector<std::uint32_t> vertexWeld;    // local vertex -> welded id
    std::vector<std::array<int, 3>> corners;  // per face, local vertex ids
    std::vector<glm::dvec2> uv;               // per local vertex, area-normalised (uv area = surface area)
    double area = 0.0;
};

namespace atlas {

constexpr double kPi = 3.14159265358979323846;

// Per-triangle distortion of a uv map (Sander et al. 2001).
struct Stretch {
    double gammaMax2, gammaMin2, uvArea;  // squared singular values of d(position)/d(uv), signed uv area
};

Stretch triangleStretch(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec2& q0,
                        const glm::dvec2& q1, const glm::dvec2& q2);

// Charts of `mesh`, flattened and aligned (ComputeCharts).
std::vector<UvChart> computeCharts(const Mesh& mesh, const UnwrapOptions& options);

// Where one chart goes in the map.
struct Placement {
    int rotation = 0, x = 0, y = 0;
    double scale = 0.0;      // texels per surface unit for this chart
    glm::dvec2 offset{0.0};  // chart uv * scale + offset = unrotated mask coordinates
    int w0 = 0, h0 = 0;      // unrotated mask size
};

// A chart's uv turned a quarter in a mask `h` texels high.
inline glm::dvec2 rotate90(const glm::dvec2& q, int h) { return {h - q.y, q.x}; }

// Packs every chart at `scale` texels per surface unit; false when one does not fit (PackCharts).
bool packAtScale(const std::vector<UvChart>& charts, double scale, int size, int padding, std::vector<Placement>& out);

}  // namespace atlas
}  // namespace nm
