#pragma once
// Flat high-poly layers over a low-poly plane, for the command-line tests of hit rules, cutoffs,
// distances and occlusion: each layer has its own normal, so a baked texel tells which layer it came from.
#include <algorithm>
#include <cmath>
#include <initializer_list>

#include <glm/glm.hpp>

#include "bake_meshes.h"
#include "core/image.h"
#include "core/mesh.h"

namespace nm::test {

// +Z tilted by `tilt` degrees towards the azimuth `azimuth` (degrees from +X towards +Y).
inline glm::vec3 tilted(float tilt, float azimuth) {
    const float t = glm::radians(tilt), a = glm::radians(azimuth);
    return {std::sin(t) * std::cos(a), std::sin(t) * std::sin(a), std::cos(t)};
}

// A quad with one normal at every corner, uvs = xy.
inline void addQuad(Mesh& m, const glm::vec3& a, const glm::vec3& b, const glm::vec3& c, const glm::vec3& d,
                    const glm::vec3& normal) {
    const auto base = static_cast<std::uint32_t>(m.positions.size());
    for (const glm::vec3& p : {a, b, c, d}) {
        m.positions.push_back(p);
        m.normals.push_back(normal);
        m.uvs.emplace_back(p.x, p.y);
    }
    m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
}

// A flat layer at height z, reaching past the low plane's [0,1]^2 so every ray meets it; its normal (not
// the geometric one) tells which layer a texel was baked from.
struct Layer {
    float z;
    glm::vec3 normal;
};

inline Mesh layers(std::initializer_list<Layer> list) {
    Mesh m;
    for (const Layer& l : list)
        addQuad(m, {-0.5f, -0.5f, l.z}, {1.5f, -0.5f, l.z}, {1.5f, 1.5f, l.z}, {-0.5f, 1.5f, l.z}, l.normal);
    return m;
}

// The low-poly: the plane z = 0 over [lo, hi]^2, uv = xy, normal +Z; its frames (ATI's or nmkit's) are
// +X, +Y, +Z, so a tangent-space texel is the high-poly normal as it is.
inline Mesh lowPlane(float lo = 0.0f, float hi = 1.0f) {
    Mesh m;
    addQuad(m, {lo, lo, 0.0f}, {hi, lo, 0.0f}, {hi, hi, 0.0f}, {lo, hi, 0.0f}, {0, 0, 1});
    return m;
}

// Hit rules: two layers in front, two behind; closest Near, furthest BehindFar, furthest in front Far,
// the normal closest to +Z BehindFlat.
inline const Layer kNear{0.1f, tilted(30, 0)}, kFar{0.3f, tilted(10, 90)}, kBehindFlat{-0.2f, {0, 0, 1}},
    kBehindFar{-0.5f, tilted(20, 180)};
// Ties: one layer in front and one behind at the same distance (a power of two, so both rays measure
// exactly 0.25); the one behind has the normal closer to the low-poly's.
inline const Layer kTieFront{0.25f, tilted(30, 0)}, kTieBehind{-0.25f, tilted(10, 180)};
// A layer behind closer than the one in front.
inline const Layer kBehindNear{-0.1f, tilted(15, 90)}, kFront{0.3f, tilted(30, 0)};

// Occlusion: a floor 0.05 above the low plane and a wall at x = 1.1, 0.5 high, long in y (so the closed
// form of an infinite wall holds), facing -X.
constexpr float kFloor = 0.05f, kWallX = 1.1f, kWallHeight = 0.5f;
inline Mesh floorAndWall() {
    Mesh m;
    addQuad(m, {-6, -6, kFloor}, {kWallX, -6, kFloor}, {kWallX, 7, kFloor}, {-6, 7, kFloor}, {0, 0, 1});
    addQuad(m, {kWallX, -6, kFloor}, {kWallX, -6, kFloor + kWallHeight}, {kWallX, 7, kFloor + kWallHeight},
            {kWallX, 7, kFloor}, {-1, 0, 0});
    return m;
}

// The unoccluded fraction of the cosine-weighted hemisphere at distance d from an infinite wall of height h.
inline double wallOcclusion(double d, double h) { return 0.5 + d / (2.0 * std::sqrt(d * d + h * h)); }

// A baked texel's vector (n * 0.5 + 0.5 decoded).
inline glm::vec3 decoded(const Image& image, int x, int y) {
    const float* p = image.at(x, y);
    return glm::vec3(2.0f * p[0] - 1.0f, 2.0f * p[1] - 1.0f, 2.0f * p[2] - 1.0f);
}

// The largest angle between any texel's decoded normal and `expected` (8-bit steps alone give ~0.4 deg).
inline double worstAngle(const Image& image, const glm::vec3& expected) {
    double worst = 0.0;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) worst = std::max(worst, angleDegrees(decoded(image, x, y), expected));
    return worst;
}

}  // namespace nm::test
