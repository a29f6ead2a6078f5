#pragma once
// Deterministic sample patterns: every "random" number is a pure function of the texel and the sample
// index, so a bake gives the same bytes for any thread count and on every run.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <glm/glm.hpp>

namespace nm::bake {

// A 32-bit integer hash with good avalanche (finaliser of a murmur-style mixer).
inline std::uint32_t hash32(std::uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352dU;
    x ^= x >> 15;
    x *= 0x846ca68bU;
    x ^= x >> 16;
    return x;
}

inline std::uint32_t hashTexel(int x, int y, std::uint32_t salt) {
    return hash32(static_cast<std::uint32_t>(x) * 0x9E3779B1U ^ hash32(static_cast<std::uint32_t>(y) + salt));
}

// Maps 32 random bits to [0,1) with 24 bits, so the result is never 1.
inline float unitFloat(std::uint32_t bits) { return static_cast<float>(bits >> 8) * (1.0f / 16777216.0f); }

// Van der Corput radical inverse in base 2, in [0,1), 24 bits exact in float.
inline float radicalInverse2(std::uint32_t i) {
    i = (i << 16) | (i >> 16);
    i = ((i & 0x00ff00ffU) << 8) | ((i & 0xff00ff00U) >> 8);
    i = ((i & 0x0f0f0f0fU) << 4) | ((i & 0xf0f0f0f0U) >> 4);
    i = ((i & 0x33333333U) << 2) | ((i & 0xccccccccU) >> 2);
    i = ((i & 0x55555555U) << 1) | ((i & 0xaaaaaaaaU) >> 1);
    return unitFloat(i);
}

// Adds `shift` modulo 1 and stays inside [0,1) (Cranley-Patterson rotation).
inline float rotate01(float u, float shift) {
    float s = u + shift;
    if (s >= 1.0f) s -= 1.0f;
    return s < 1.0f ? s : 0.0f;
}

// A cosine-weighted direction around +Z from (u1, u2) in [0,1)^2; z > 0 always.
inline glm::vec3 cosineHemisphere(float u1, float u2) {
    const float r = std::sqrt(u1);
    const float phi = 6.28318530717958647692f * u2;
    return {r * std::cos(phi), r * std::sin(phi), std::sqrt(1.0f - u1)};
}

// Cosine-weighted directions around +Z for a fixed point set, each texel's set rotated (Cranley-Patterson)
// by its own shifts. The azimuth's shift is applied as a 2-D rotation of precomputed unit vectors, so a ray
// costs two square roots instead of a sine and a cosine: local(k, rotation(s1, s2)) is
// cosineHemisphere(rotate01(u1, s1), rotate01(u2, s2)) up to rounding.
class HemispherePattern {
public:
    struct Rotation {
        float shift1, cosine, sine;
    };

    HemispherePattern() = default;
    explicit HemispherePattern(const std::vector<glm::vec2>& points);

    std::size_t size() const { return radial_.size(); }
    static Rotation rotation(float shift1, float shift2);

    glm::vec3 local(std::size_t k, const Rotation& r) const {
        const float u1 = rotate01(radial_[k], r.shift1);
        const float radius = std::sqrt(u1);
        const float ax = azimuthCos_[k], ay = azimuthSin_[k];
        return {radius * (ax * r.cosine - ay * r.sine), radius * (ay * r.cosine + ax * r.sine), std::sqrt(1.0f - u1)};
    }

    // local(k, r) for every k, into three arrays of size(), four at a time (what the baker traces; local() is
    // its definition, equal to it as long as the compiler does not fuse multiplies and adds).
    void locals(const Rotation& r, float* x, float* y, float* z) const;

private:
    std::vector<float> radial_;
    std::vector<float> azimuthCos_, azimuthSin_;  // of 2 pi u2
};

// An orthonormal basis (t, b) around the unit vector n (Duff et al. 2017, branchless).
inline void orthonormalBasis(const glm::vec3& n, glm::vec3& t, glm::vec3& b) {
    const float sign = std::copysign(1.0f, n.z);
    const float a = -1.0f / (sign + n.z);
    const float c = n.x * n.y * a;
    t = {1.0f + sign * n.x * n.x * a, sign * c, -sign * n.x};
    b = {c, sign + n.y * n.y * a, -n.y};
}

// A Hammersley point set of `count` points in [0,1)^2: ((i + 0.5) / count, radicalInverse(i)).
std::vector<glm::vec2> hammersley(int count);

// Sub-texel sample offsets in texel units, in [-0.5, 0.5)^2. One sample is the centre. ATI's sizes
// 5, 10, 17, ..., 122 (m*m + 1) are the centre plus an m x m stratified grid; other counts use a
// Hammersley set (with the centre first).
std::vector<glm::vec2> texelSamplePattern(int count);

}  // namespace nm::bake
