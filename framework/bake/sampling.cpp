#include "bake/sampling.h"

#include <cmath>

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
    radial_.reserve(points.size());
    azimuth_.reserve(points.size());
    for (const glm::vec2& p : points) {
        const double phi = 6.283185307179586 * p.y;
        radial_.push_back(p.x);
        azimuth_.emplace_back(static_cast<float>(std::cos(phi)), static_cast<float>(std::sin(phi)));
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
