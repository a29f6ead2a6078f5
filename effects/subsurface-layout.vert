// Texture coordinates become the 2-D position: the triangle lands on its own texels.
in vec3 aPosition;
in vec3 aNormal;
in vec2 aUv;
out vec3 vNormal;
out vec3 vPosition;
void main() {
    vNormal = aNormal;
    vPosition = aPosition;
    gl_Position = vec4(aUv * 2.0 - 1.0, 0.0, 1.0);
}
