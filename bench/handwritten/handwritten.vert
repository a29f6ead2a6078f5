in vec3 aPosition;
in vec3 aNormal;
in vec2 aUv;
in vec4 aTangent;
uniform mat4 uModelViewProjection;
uniform vec3 uEyePosObject;
out vec2 vUv;
out vec3 vNormal;
out vec4 vTangent;
out vec3 vToEye;
out float vEyeDistance;
void main() {
    vUv = aUv;
    vNormal = aNormal;
    vTangent = aTangent;
    vToEye = uEyePosObject - aPosition;
    vEyeDistance = length(vToEye);
    gl_Position = uModelViewProjection * vec4(aPosition, 1.0);
}
