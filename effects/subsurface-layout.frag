in vec3 vNormal;
in vec3 vPosition;
#ifndef POSITIONS
uniform vec3 uLightDirObject;
#endif
out vec4 fragColor;
void main() {
#ifdef POSITIONS
    fragColor = vec4(vPosition, 1.0);
#else
    // Light entering the surface: irradiance from the one directional light (alpha marks covered texels).
    fragColor = vec4(vec3(max(dot(normalize(vNormal), uLightDirObject), 0.0)), 1.0);
#endif
}
