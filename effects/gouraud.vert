// Lighting is evaluated here, once per vertex, and interpolated across each triangle.
in vec3 aPosition;
in vec3 aNormal;

uniform mat4 uModelViewProjection;
uniform vec3 uLightDirObject;
uniform vec3 uEyePosObject;

out vec3 vColor;

void main() {
    vec3 n = normalize(aNormal);
    vColor = shade(n, uLightDirObject, normalize(uEyePosObject - aPosition));
    gl_Position = uModelViewProjection * vec4(aPosition, 1.0);
}
