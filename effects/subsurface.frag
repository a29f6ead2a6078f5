in vec3 vNormal;
in vec3 vToEye;
in vec3 vScattered;
uniform vec3 uLightDirObject;
uniform float uTranslucency;  // share of the diffuse light that scatters before it leaves
out vec4 fragColor;
void main() {
    vec3 n = normalize(vNormal);
    float nDotL = max(dot(n, uLightDirObject), 0.0);
    vec3 surface = shadeWithAmbient(n, uLightDirObject, normalize(vToEye), uAmbient) - uDiffuse * nDotL * uTranslucency;
    fragColor = vec4(surface + uTranslucency * vScattered, 1.0);
}
