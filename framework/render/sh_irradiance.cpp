#include "render/sh_irradiance.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"

namespace nm::render {

std::array<float, 9> shBasis(const glm::vec3& d) {
    const float x = d.x, y = d.y, z = d.z;
    return {0.282095f,
            0.488603f * y,
            0.488603f * z,
            0.488603f * x,
            1.092548f * x * y,
            1.092548f * y * z,
            0.315392f * (3.0f * z * z - 1.0f),
            1.092548f * x * z,
            0.546274f * (x * x - y * y)};
}

glm::vec3 equirectDirection(double x, double y, int width, int height) {
    const double phi = 2.0 * std::numbers::pi * x / width;
    const double theta = std::numbers::pi * y / height;
    return {static_cast<float>(std::sin(theta) * std::sin(phi)), static_cast<float>(std::cos(theta)),
            static_cast<float>(std::sin(theta) * std::cos(phi))};
}

ShIrradiance projectIrradiance(const Image& env) {
    if (env.empty() || env.channels < 1) throw Error("environment: expected a non-empty equirectangular image");
    std::array<glm::dvec3, 9> sum{};
    const double dPhi = 2.0 * std::numbers::pi / env.width, dTheta = std::numbers::pi / env.height;
    for (int y = 0; y < env.height; ++y) {
        const double theta = (y + 0.5) * dTheta;
        // Solid angle of a texel: sin(theta) dtheta dphi.
        const double weight = std::sin(theta) * dTheta * dPhi;
        for (int x = 0; x < env.width; ++x) {
            const float* p = env.at(x, y);
            const glm::dvec3 radiance = env.channels >= 3 ? glm::dvec3(p[0], p[1], p[2]) : glm::dvec3(p[0]);
            const auto basis = shBasis(equirectDirection(x + 0.5, y + 0.5, env.width, env.height));
            for (int i = 0; i < 9; ++i) sum[i] += radiance * (static_cast<double>(basis[i]) * weight);
        }
    }
    constexpr double a0 = std::numbers::pi, a1 = 2.0 * std::numbers::pi / 3.0, a2 = std::numbers::pi / 4.0;
    const double band[9] = {a0, a1, a1, a1, a2, a2, a2, a2, a2};
    ShIrradiance sh;
    for (int i = 0; i < 9; ++i) sh[i] = glm::vec3(sum[i] * band[i]);
    return sh;
}

glm::vec3 evaluateIrradiance(const ShIrradiance& sh, const glm::vec3& n) {
    const auto basis = shBasis(n);
    glm::vec3 e(0.0f);
    for (int i = 0; i < 9; ++i) e += sh[i] * basis[i];
    return e;
}

Image proceduralSky(int width, int height) {
    Image sky(width, height, 3);
    const glm::vec3 zenith(0.10f, 0.22f, 0.55f), horizon(0.55f, 0.58f, 0.60f), ground(0.12f, 0.10f, 0.08f);
    const glm::vec3 sunSide = glm::normalize(glm::vec3(-0.5f, 0.5f, 0.7f));
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const glm::vec3 d = equirectDirection(x + 0.5, y + 0.5, width, height);
            glm::vec3 c;
            if (d.y >= 0.0f) c = glm::mix(horizon, zenith, std::pow(d.y, 0.6f));
            else c = glm::mix(horizon * 0.5f, ground, std::min(1.0f, -d.y * 4.0f));
            // A broad warm glow rather than a sharp sun: diffuse lighting only sees low frequencies.
            const float glow = std::pow(std::max(0.0f, glm::dot(d, sunSide)), 4.0f);
            c += glow * glm::vec3(0.45f, 0.35f, 0.20f);
            float* p = sky.at(x, y);
            p[0] = c.x, p[1] = c.y, p[2] = c.z;
        }
    return sky;
}

const ShIrradiance& proceduralSkyIrradiance() {
    static const ShIrradiance sh = projectIrradiance(proceduralSky());
    return sh;
}

}  // namespace nm::render
