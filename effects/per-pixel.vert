// Carries the object-space normal and position; lighting happens per pixel.
in vec3 aPosition;
in vec3 aNormal;

uniform mat4 uModelViewProjection;

out vec3 vNormalObject;
out vec3 vPositionObject;

void main() {
    vNormalObject = aNormal;
    vPositionObject = aPosition;
    gl_Position = uModelViewProjection * vec4(aPosition, 1.0);
}
