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
    // SSE2 (every x86-64 CPU) by hand: the compiler keeps scalar sqrt calls for errno's sake.
    const std::size_t n = radial_.size(), blocks = n / 4 * 4;
    const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps(), shift = _mm_set1_ps(r.shift1);
    const __m128 c = _mm_set1_ps(r.cosine), sn = _mm_set1_ps(r.sine);
    for (std::size_t k = 0; k < blocks; k += 4) {
        // rotate01: u + shift, less 1 from 1 up, and 0 for what still rounds to 1.
        __m128 u1 = _mm_add_ps(_mm_loadu_ps(&radial_[k]), shift);
        u1 = _mm_sub_ps(u1, _mm_and_ps(_mm_cmpge_ps(u1, one), one));
        u1 = _mm_and_ps(u1, _mm_cmplt_ps(u1, one));
        const __m128 radius = _mm_sqrt_ps(u1);
        const __m128 ax = _mm_loadu_ps(&azimuthCos_[k]), ay = _mm_loadu_ps(&azimuthSin_[k]);
        _mm_storeu_ps(x + k, _mm_mul_ps(radius, _mm_sub_ps(_mm_mul_ps(ax, c), _mm_mul_ps(ay, sn))));
        _mm_storeu_ps(y + k, _mm_mul_ps(radius, _mm_add_ps(_mm_mul_ps(ay, c), _mm_mul_ps(ax, sn))));
        _mm_storeu_ps(z + k, _mm_sqrt_ps(_mm_max_ps(_mm_sub_ps(one, u1), zero)));
    }
    for (std::size_t k = blocks; k < n; ++k) {
        const glm::vec3 d = local(k, r);
        x[k] = d.x;
        y[k] = d.y;
        z[k] = d.z;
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
