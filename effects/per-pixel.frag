in vec3 vNormalObject;
in vec3 vPositionObject;

uniform vec3 uLightDirObject;
uniform vec3 uEyePosObject;

out vec4 fragColor;

void main() {
    // Interpolation shortens the normal; renormalise.
    vec3 toEye = normalize(uEyePosObject - vPositionObject);
    vec3 n = dot(vNormalObject, vNormalObject) > 1e-12 ? normalize(vNormalObject) : toEye;
    fragColor = vec4(shade(n, uLightDirObject, toEye), 1.0);
}
