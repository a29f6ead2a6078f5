// Shared lighting: ambient + Lambert diffuse + Blinn-Phong specular for one directional light.
// All vectors are unit length and in the same space (object space in nmkit's effects).
uniform vec3 uAmbient;
uniform vec3 uDiffuse;
#ifdef SPECULAR
uniform vec3 uSpecular;
uniform float uShininess;
#endif

// `ambient` is the light arriving from everywhere (uAmbient, or occluded, or the environment's irradiance / pi).
vec3 shadeWithAmbient(vec3 n, vec3 toLight, vec3 toEye, vec3 ambient) {
    float nDotL = max(dot(n, toLight), 0.0);
    vec3 color = uDiffuse * (ambient + vec3(nDotL));
#ifdef SPECULAR
    // No highlight on the side facing away from the light.
    if (nDotL > 0.0) color += uSpecular * pow(max(dot(n, normalize(toLight + toEye)), 0.0), uShininess);
#endif
    return color;
}

vec3 shade(vec3 n, vec3 toLight, vec3 toEye) { return shadeWithAmbient(n, toLight, toEye, uAmbient); }
