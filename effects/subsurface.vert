in vec3 aPosition;
in vec3 aNormal;
uniform mat4 uModelViewProjection;
uniform vec3 uEyePosObject;
uniform sampler2D uVertexLight;
out vec3 vNormal;
out vec3 vToEye;
out vec3 vScattered;
void main() {
    // One texel per vertex, rows of textureSize().x vertices.
    int width = textureSize(uVertexLight, 0).x;
    vScattered = texelFetch(uVertexLight, ivec2(gl_VertexID % width, gl_VertexID / width), 0).rgb;
    vNormal = aNormal;
    vToEye = uEyePosObject - aPosition;
    gl_Position = uModelViewProjection * vec4(aPosition, 1.0);
}
