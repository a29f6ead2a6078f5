// Diffuse environment lighting from 9 SH coefficients of irradiance (framework/render/sh_irradiance.h,
// same basis order and constants). The normal is in world space (+Y up, as the environment image).
#ifdef ENVIRONMENT
uniform vec3 uShIrradiance[9];

vec3 environmentIrradiance(vec3 n) {
    return uShIrradiance[0] * 0.282095
         + uShIrradiance[1] * (0.488603 * n.y)
         + uShIrradiance[2] * (0.488603 * n.z)
         + uShIrradiance[3] * (0.488603 * n.x)
         + uShIrradiance[4] * (1.092548 * n.x * n.y)
         + uShIrradiance[5] * (1.092548 * n.y * n.z)
         + uShIrradiance[6] * (0.315392 * (3.0 * n.z * n.z - 1.0))
         + uShIrradiance[7] * (1.092548 * n.x * n.z)
         + uShIrradiance[8] * (0.546274 * (n.x * n.x - n.y * n.y));
}
#endif
