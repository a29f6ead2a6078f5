#include "bake/uv_raster.h"

#include <algorithm>
#include <cmath>

#include <tbb/parallel_for.h>

namespace nm::bake {

namespace {

double cross2(const glm::dvec2& a, const glm::dvec2& b) { return a.x * b.y - a.y * b.x; }

}  // namespace

UvTriangle uvTriangle(const Mesh& mesh, std::size_t triangle, int width, int height) {
    UvTriangle t;
    for (int k = 0; k < 3; ++k) {
        const glm::vec2 uv = mesh.uvs[mesh.indices[3 * triangle + k]];
        t.p[k] = {static_cast<double>(uv.x) * width - 0.5, (1.0 - static_cast<double>(uv.y)) * height - 0.5};
    }
    const double area2 = cross2(t.p[1] - t.p[0], t.p[2] - t.p[0]);
    // Below a millionth of a texel the barycentrics are all rounding noise.
    t.degenerate = !(std::abs(area2) > 1e-6) || !std::isfinite(area2);
    return t;
}

glm::dvec3 nearestBarycentrics(const UvTriangle& tri, const glm::dvec2& point, double* distance) {
    const glm::dvec2 e1 = tri.p[1] - tri.p[0], e2 = tri.p[2] - tri.p[0];
    const double area2 = cross2(e1, e2);
    const glm::dvec2 d = point - tri.p[0];
    const double b1 = cross2(d, e2) / area2, b2 = cross2(e1, d) / area2, b0 = 1.0 - b1 - b2;
    if (b0 >= 0.0 && b1 >= 0.0 && b2 >= 0.0) {
        *distance = 0.0;
        return {b0, b1, b2};
    }
    // Outside: the nearest point lies on one of the edges.
    double best = INFINITY;
    glm::dvec3 bary{1.0, 0.0, 0.0};
    for (int k = 0; k < 3; ++k) {
        const glm::dvec2 a = tri.p[k], b = tri.p[(k + 1) % 3];
        const glm::dvec2 ab = b - a;
        const double len2 = glm::dot(ab, ab);
        const double s = len2 > 0.0 ? std::clamp(glm::dot(point - a, ab) / len2, 0.0, 1.0) : 0.0;
        const glm::dvec2 q = a + s * ab;
        const double dist = glm::length(point - q);
        if (dist < best) {
            best = dist;
            bary = glm::dvec3(0.0);
            bary[k] = 1.0 - s;
            bary[(k + 1) % 3] = s;
        }
    }
    *distance = best;
    return bary;
}

UvRaster rasterizeUvs(const Mesh& mesh, int width, int height, bool conservative) {
    UvRaster raster;
    raster.width = width;
    raster.height = height;
    raster.owners.assign(static_cast<std::size_t>(width) * height, TexelOwner{});
    if (!mesh.hasUvs()) return raster;
    std::vector<UvTriangle> triangles(mesh.triangleCount());
    std::vector<glm::ivec4> boxes(mesh.triangleCount());  // x0, y0, x1, y1 in texels; empty when x0 > x1
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const UvTriangle tri = uvTriangle(mesh, t, width, height);
        triangles[t] = tri;
        boxes[t] = glm::ivec4(1, 1, 0, 0);
        if (tri.degenerate) {
            ++raster.degenerateTriangles;
            continue;
        }
        const glm::dvec2 lo = glm::min(glm::min(tri.p[0], tri.p[1]), tri.p[2]);
        const glm::dvec2 hi = glm::max(glm::max(tri.p[0], tri.p[1]), tri.p[2]);
        // Texel squares reach 0.5 beyond their centres; clamp before converting so huge uvs stay in range.
        auto clampTo = [](double v, int n) { return std::clamp(v, -1.0, static_cast<double>(n)); };
        boxes[t] = glm::ivec4(std::max(0, static_cast<int>(std::ceil(clampTo(lo.x - 0.5, width)))),
                              std::max(0, static_cast<int>(std::ceil(clampTo(lo.y - 0.5, height)))),
                              std::min(width - 1, static_cast<int>(std::floor(clampTo(hi.x + 0.5, width)))),
                              std::min(height - 1, static_cast<int>(std::floor(clampTo(hi.y + 0.5, height)))));
    }
    constexpr int kBand = 16;
    const int bands = (height + kBand - 1) / kBand;
    tbb::parallel_for(0, bands, [&](int band) {
        const int by0 = band * kBand, by1 = std::min(height - 1, by0 + kBand - 1);
        for (std::size_t t = 0; t < triangles.size(); ++t) {
            const glm::ivec4 box = boxes[t];
            const int y0 = std::max(box.y, by0), y1 = std::min(box.w, by1);
            if (box.x > box.z || y0 > y1) continue;
            const UvTriangle& tri = triangles[t];
            // Edge functions with inward normals, for the separating-axis test against each texel square.
            const double orientation = cross2(tri.p[1] - tri.p[0], tri.p[2] - tri.p[0]) > 0.0 ? 1.0 : -1.0;
            glm::dvec2 normal[3];
            double offset[3], reach[3];
            for (int k = 0; k < 3; ++k) {
                const glm::dvec2 a = tri.p[k], b = tri.p[(k + 1) % 3];
                normal[k] = orientation * glm::dvec2(-(b.y - a.y), b.x - a.x);
                offset[k] = -glm::dot(normal[k], a);
                reach[k] = 0.5 * (std::abs(normal[k].x) + std::abs(normal[k].y));
            }
            // Edge function k is twice the area opposite vertex k + 2: inside, it gives the barycentrics.
            const double twiceArea = std::abs(cross2(tri.p[1] - tri.p[0], tri.p[2] - tri.p[0]));
            for (int y = y0; y <= y1; ++y) {
                for (int x = box.x; x <= box.z; ++x) {
                    const glm::dvec2 c(x, y);
                    double edge[3];
                    bool separated = false;
                    for (int k = 0; k < 3 && !separated; ++k) {
                        edge[k] = glm::dot(normal[k], c) + offset[k];
                        separated = edge[k] + reach[k] < 0.0;
                    }
                    if (separated) continue;
                    double distance = 0.0;
                    glm::dvec3 bary;
                    if (edge[0] >= 0.0 && edge[1] >= 0.0 && edge[2] >= 0.0)
                        bary = glm::dvec3(edge[1], edge[2], edge[0]) / twiceArea;
                    else
                        bary = nearestBarycentrics(tri, c, &distance);
                    if (!conservative && distance > 0.0) continue;
                    TexelOwner& owner = raster.owners[static_cast<std::size_t>(y) * width + x];
                    const float d = static_cast<float>(distance);
                    if (owner.triangle < 0 || d < owner.distance) owner = {static_cast<std::int32_t>(t), d, glm::vec3(bary)};
                }
            }
        }
    });
    return raster;
}

}  // namespace nm::bake
