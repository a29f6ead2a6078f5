#include "bake/sampling.h"

#include <cmath>

#include <emmintrin.h>

namespace nm::bake {

std::vector<glm::vec2> hammersley(int count) {
    std::vector<glm::vec2> points;
    points.reserve(static_cast<std::size_t>(count));
    for (int i = 0; i < count; ++i)
        points.emplace_back((static_cast<float>(i) + 0.5f) / static_cast<float>(count),
                            radicalInverse2(static_cast<std::uint32_t>(i)));
    return points;
}

HemispherePattern::HemispherePattern(const std::vector<glm::vec2>& points) {
    for (const glm::vec2& p : points) {
        const double phi = 6.283185307179586 * p.y;
        radial_.push_back(p.x);
        azimuthCos_.push_back(static_cast<float>(std::cos(phi)));
        azimuthSin_.push_back(static_cast<float>(std::sin(phi)));
    }
}

void HemispherePattern::locals(const Rotation& r, float* x, float* y, float* z) const {
    // SSE2 (every x86-64 CPU) by hand: the compiler keeps scalar sqrt calls for errno's sake. The last
    // one to three go through the same lanes (padded), so every direction is computed alike.
    const std::size_t n = radial_.size();
    const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps(), shift = _mm_set1_ps(r.shift1);
    const __m128 c = _mm_set1_ps(r.cosine), sn = _mm_set1_ps(r.sine);
    for (std::size_t k = 0; k < n; k += 4) {
        alignas(16) float in[3][4] = {}, out[3][4];
        const float *radial = &radial_[k], *azx = &azimuthCos_[k], *azy = &azimuthSin_[k];
        const bool whole = k + 4 <= n;
        if (!whole) {
            for (std::size_t j = 0; k + j < n; ++j) {
                in[0][j] = radial_[k + j];
                in[1][j] = azimuthCos_[k + j];
                in[2][j] = azimuthSin_[k + j];
            }
            radial = in[0];
            azx = in[1];
            azy = in[2];
        }
        // rotate01: u + shift, less 1 from 1 up, and 0 for what still rounds to 1.
        __m128 u1 = _mm_add_ps(_mm_loadu_ps(radial), shift);
        u1 = _mm_sub_ps(u1, _mm_and_ps(_mm_cmpge_ps(u1, one), one));
        u1 = _mm_and_ps(u1, _mm_cmplt_ps(u1, one));
        const __m128 radius = _mm_sqrt_ps(u1);
        const __m128 ax = _mm_loadu_ps(azx), ay = _mm_loadu_ps(azy);
        const __m128 lx = _mm_mul_ps(radius, _mm_sub_ps(_mm_mul_ps(ax, c), _mm_mul_ps(ay, sn)));
        const __m128 ly = _mm_mul_ps(radius, _mm_add_ps(_mm_mul_ps(ay, c), _mm_mul_ps(ax, sn)));
        const __m128 lz = _mm_sqrt_ps(_mm_max_ps(_mm_sub_ps(one, u1), zero));
        if (whole) {
            _mm_storeu_ps(x + k, lx);
            _mm_storeu_ps(y + k, ly);
            _mm_storeu_ps(z + k, lz);
            continue;
        }
        _mm_store_ps(out[0], lx);
        _mm_store_ps(out[1], ly);
        _mm_store_ps(out[2], lz);
        for (std::size_t j = 0; k + j < n; ++j) {
            x[k + j] = out[0][j];
            y[k + j] = out[1][j];
            z[k + j] = out[2][j];
        }
    }
}

HemispherePattern::Rotation HemispherePattern::rotation(float shift1, float shift2) {
    const double phi = 6.283185307179586 * shift2;
    return {shift1, static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi))};
}

std::vector<glm::vec2> texelSamplePattern(int count) {
    std::vector<glm::vec2> offsets{{0.0f, 0.0f}};
    if (count <= 1) return offsets;
    const int m = static_cast<int>(std::lround(std::sqrt(static_cast<double>(count - 1))));
    if (m * m == count - 1) {
        for (int j = 0; j < m; ++j)
            for (int i = 0; i < m; ++i)
                offsets.emplace_back((static_cast<float>(i) + 0.5f) / static_cast<float>(m) - 0.5f,
                                     (static_cast<float>(j) + 0.5f) / static_cast<float>(m) - 0.5f);
        return offsets;
    }
    for (const glm::vec2& p : hammersley(count - 1)) offsets.push_back(p - glm::vec2(0.5f));
    return offsets;
}

}  // namespace nm::bake
