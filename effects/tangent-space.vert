// Tangent-space normal mapping. Two ways to bring light and normal together:
//  - the article's vsBump (default): the light and eye vectors are moved into tangent space here,
//    per vertex, with three dot products each against the tangent, bitangent and normal;
//  - PER_PIXEL_TBN: the frame itself is interpolated and the map's normal goes to object space per pixel.
in vec3 aPosition;
in vec3 aNormal;
in vec2 aUv;
in vec4 aTangent;
#ifndef PER_PIXEL_TBN
in vec3 aBitangent;
#endif

uniform mat4 uModelViewProjection;
uniform vec3 uLightDirObject;
uniform vec3 uEyePosObject;

out vec2 vUv;
#ifdef PER_PIXEL_TBN
out vec3 vNormal;
out vec4 vTangent;
out vec3 vToEye;
#else
out vec3 vLightTangent;
out vec3 vEyeTangent;
#endif
#ifdef DETAIL_MAP
out float vEyeDistance;
#endif

void main() {
    vUv = aUv;
    vec3 toEye = uEyePosObject - aPosition;
#ifdef PER_PIXEL_TBN
    vNormal = aNormal;
    vTangent = aTangent;
    vToEye = toEye;
#else
    vLightTangent = vec3(dot(uLightDirObject, aTangent.xyz), dot(uLightDirObject, aBitangent), dot(uLightDirObject, aNormal));
    vEyeTangent = vec3(dot(toEye, aTangent.xyz), dot(toEye, aBitangent), dot(toEye, aNormal));
#endif
#ifdef DETAIL_MAP
    vEyeDistance = length(toEye);
#endif
    gl_Position = uModelViewProjection * vec4(aPosition, 1.0);
}
