#pragma once
// Diffuse environment lighting as 9 spherical-harmonic coefficients of irradiance
// (Ramamoorthi & Hanrahan, "An Efficient Representation for Irradiance Environment Maps", 2001).
// An equirectangular radiance image is projected once on the CPU; the shader (effects/environment.glsl)
// evaluates the same 9-term sum at a normal.
//
// Equirectangular convention (world space, +Y up): image column x is the azimuth
// phi = 2*pi*(x + 0.5)/W measured from +Z towards +X, row y (0 = top) is the polar angle
// theta = pi*(y + 0.5)/H from +Y. Direction = (sin theta sin phi, cos theta, sin theta cos phi).
#include <array>

#include <glm/glm.hpp>

#include "core/image.h"

namespace nm::render {

// E_lm = A_l * L_lm in the order (0,0) (1,-1) (1,0) (1,1) (2,-2) (2,-1) (2,0) (2,1) (2,2), RGB each.
using ShIrradiance = std::array<glm::vec3, 9>;

// The real SH basis Y_lm(d) for unit d, in the order above.
std::array<float, 9> shBasis(const glm::vec3& d);
// Direction of an equirectangular texel centre (see the convention above).
glm::vec3 equirectDirection(double x, double y, int width, int height);

// Projects radiance (RGB or more channels, first three used; one channel = grey) with each texel
// weighted by its solid angle, then convolves with the clamped cosine (A_0 = pi, A_1 = 2pi/3, A_2 = pi/4).
ShIrradiance projectIrradiance(const Image& equirectRadiance);
// Irradiance E(n) at a unit normal (not divided by pi).
glm::vec3 evaluateIrradiance(const ShIrradiance& sh, const glm::vec3& n);

// The built-in sky used when no environment is given: a blue zenith, a bright hazy horizon, a warm
// sun-lit side and a darker ground (linear radiance, about 0.1..0.6).
Image proceduralSky(int width = 128, int height = 64);
// projectIrradiance(proceduralSky()), computed once.
const ShIrradiance& proceduralSkyIrradiance();

}  // namespace nm::render
