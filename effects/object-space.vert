// Nothing is lit here: the vertex stage only carries uv and the object-space position.
in vec3 aPosition;
in vec2 aUv;

uniform mat4 uModelViewProjection;

out vec2 vUv;
out vec3 vPositionObject;

void main() {
    vUv = aUv;
    vPositionObject = aPosition;
    gl_Position = uModelViewProjection * vec4(aPosition, 1.0);
}
