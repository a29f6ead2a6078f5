#pragma once
// Conservative rasterisation of a mesh's uv layout: every texel whose square a triangle touches gets
// an owner triangle and the barycentrics of the point of that triangle nearest the texel centre.
// Texel (x, y) has its centre at uv ((x + 0.5) / W, 1 - (y + 0.5) / H) (row 0 is the top row).
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

#include "core/mesh.h"

namespace nm::bake {

struct TexelOwner {
    std::int32_t triangle = -1;  // -1: no triangle touches the texel
    float distance = 0.0f;       // texels from the centre to the triangle (0: centre inside)
    glm::vec3 barycentrics{0.0f};  // of the triangle's point nearest the texel centre
};

// A triangle's corners in texel coordinates, where texel (x, y) has its centre at (x, y).
struct UvTriangle {
    glm::dvec2 p[3];
    bool degenerate = true;  // zero (or tiny) uv area: never owns a texel
};

UvTriangle uvTriangle(const Mesh& mesh, std::size_t triangle, int width, int height);

// Barycentrics of the point of `tri` nearest to `point` (texel coordinates); also its distance.
glm::dvec3 nearestBarycentrics(const UvTriangle& tri, const glm::dvec2& point, double* distance);

struct UvRaster {
    int width = 0, height = 0;
    std::vector<TexelOwner> owners;  // row-major, width * height
    std::size_t degenerateTriangles = 0;

    const TexelOwner& at(int x, int y) const { return owners[static_cast<std::size_t>(y) * width + x]; }
};

// Owner rules (deterministic): the smallest distance wins; on a tie the lower triangle index wins.
// Rows are rasterised in parallel bands, each visiting triangles in index order.
// conservative = false keeps only texels whose centre lies inside a triangle.
UvRaster rasterizeUvs(const Mesh& mesh, int width, int height, bool conservative = true);

}  // namespace nm::bake
