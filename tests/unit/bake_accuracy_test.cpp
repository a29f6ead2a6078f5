// The baker against analytic truth: a flat low-poly plane over a high-poly sum-of-sines heightfield,
// compared with the exact normal at every texel centre uv ((x+0.5)/W, 1-(y+0.5)/H).
#include <algorithm>
#include <cstdio>
#include <vector>

#include <gtest/gtest.h>

#include "bake/baker.h"
#include "bake/uv_raster.h"
#include "geometry/tangent_frames.h"
#include "io/mesh_io.h"
#include "bake_meshes.h"
#include "io/image.h"
#include "support/test_data.h"

namespace {

struct ErrorStats {
    double mean = 0.0, p99 = 0.0, max = 0.0;
};

struct Scene {
    nm::Mesh low, high;
    glm::mat3 rotation{1.0f};
    nm::test::SineField field;
};

// The setup rotated off the axes, so object and tangent space really differ.
Scene sineScene() {
    Scene s;
    s.rotation = glm::mat3(glm::rotate(glm::mat4(1.0f), 0.7f, glm::normalize(glm::vec3(1, 2, 3))));
    s.low = nm::test::flatPlane(0, 0, 1, 1, 0.0f, 4);
    s.high = nm::test::gridMesh(
        320, 320, 0, 0, 1, 1, [&](float x, float y) { return s.field.height(x, y); },
        [&](float x, float y) { return s.field.normal(x, y); });
    const glm::vec3 offset(0.3f, -0.2f, 0.5f);
    nm::test::transformMesh(s.low, s.rotation, offset);
    nm::test::transformMesh(s.high, s.rotation, offset);
    return s;
}

// Decodes the written file and measures the angle to the analytic normal at each texel centre.
ErrorStats measure(const Scene& s, const nm::Image& image, nm::bake::Space space) {
    std::vector<double> errors;
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const float u = (x + 0.5f) / image.width, v = 1.0f - (y + 0.5f) / image.height;
            glm::vec3 truth = s.field.normal(u, v);
            if (space == nm::bake::Space::Object) truth = s.rotation * truth;
            const float* p = image.at(x, y);
            const glm::vec3 decoded(2.0f * p[0] - 1.0f, 2.0f * p[1] - 1.0f, 2.0f * p[2] - 1.0f);
            errors.push_back(nm::test::angleDegrees(decoded, truth));
        }
    std::sort(errors.begin(), errors.end());
    ErrorStats e;
    for (double d : errors) e.mean += d;
    e.mean /= static_cast<double>(errors.size());
    e.p99 = errors[errors.size() * 99 / 100];
    e.max = errors.back();
    return e;
}

ErrorStats bakeAndMeasure(nm::bake::Space space, nm::PixelFormat format, const char* file, int size = 256) {
    const Scene s = sineScene();
    nm::bake::BakeOptions settings;
    settings.width = settings.height = size;
    settings.space = space;
    nm::bake::Stats stats;
    const nm::bake::Maps maps = nm::bake::bake(s.low, s.high, settings, &stats);
    EXPECT_EQ(stats.misses, 0u);
    EXPECT_EQ(stats.coveredTexels, static_cast<std::uint64_t>(size) * size);
    const auto path = nm::test::scratchDir() / file;
    nm::writeImage(path, nm::bake::encodeVectors(maps.normals, maps.coverage, glm::vec3(0.5f)), format);
    const ErrorStats e = measure(s, nm::readImage(path), space);
    std::printf("  %s: mean %.4f deg, p99 %.4f deg, max %.4f deg\n", file, e.mean, e.p99, e.max);
    return e;
}

}  // namespace

// The high-poly grid (320^2 quads) interpolates normals linearly: about 0.01 deg of error of its own.
// Rounding to 8 bits alone costs about 0.17 deg mean / 0.31 deg at the 99th percentile.
TEST(BakeAccuracy, ObjectSpace8BitMatchesAnalyticNormals) {
    const ErrorStats e = bakeAndMeasure(nm::bake::Space::Object, nm::PixelFormat::UInt8, "object8.png");
    EXPECT_LE(e.mean, 0.25) << "p99 " << e.p99;
    EXPECT_LE(e.p99, 0.5) << "mean " << e.mean;
}

TEST(BakeAccuracy, TangentSpace8BitMatchesAnalyticNormals) {
    const ErrorStats e = bakeAndMeasure(nm::bake::Space::Tangent, nm::PixelFormat::UInt8, "tangent8.png");
    EXPECT_LE(e.mean, 0.25) << "p99 " << e.p99;
    EXPECT_LE(e.p99, 0.5) << "mean " << e.mean;
}

TEST(BakeAccuracy, ObjectSpace16BitWithin005Degrees) {
    const ErrorStats e = bakeAndMeasure(nm::bake::Space::Object, nm::PixelFormat::UInt16, "object16.png");
    EXPECT_LE(e.mean, 0.05) << "p99 " << e.p99;
    EXPECT_LE(e.p99, 0.05) << "mean " << e.mean;
}

TEST(BakeAccuracy, TangentSpaceFloatWithin005Degrees) {
    const ErrorStats e = bakeAndMeasure(nm::bake::Space::Tangent, nm::PixelFormat::Float32, "tangent.exr");
    EXPECT_LE(e.mean, 0.05) << "p99 " << e.p99;
    EXPECT_LE(e.p99, 0.05) << "mean " << e.mean;
}

TEST(BakeAccuracy, At512ObjectSpace8BitAndTangentSpace16Bit) {
    const ErrorStats o = bakeAndMeasure(nm::bake::Space::Object, nm::PixelFormat::UInt8, "object8_512.png", 512);
    EXPECT_LE(o.mean, 0.25);
    EXPECT_LE(o.p99, 0.5);
    const ErrorStats t = bakeAndMeasure(nm::bake::Space::Tangent, nm::PixelFormat::UInt16, "tangent16_512.png", 512);
    EXPECT_LE(t.mean, 0.05);
    EXPECT_LE(t.p99, 0.05);
}

// A mirrored uv layout (u runs against +X) flips the tangent; the tangent-space map must still decode
// to the right normal through the mesh's own frame.
TEST(BakeAccuracy, MirroredTangentFrameDecodesThroughItsFrame) {
    Scene s = sineScene();
    for (auto& uv : s.low.uvs) uv.x = 1.0f - uv.x;
    for (auto& t : s.low.tangents) t = glm::vec4(-glm::vec3(t), -1.0f);
    nm::bake::BakeOptions settings;
    settings.width = settings.height = 64;
    settings.space = nm::bake::Space::Tangent;
    const nm::bake::Maps maps = nm::bake::bake(s.low, s.high, settings);
    double worst = 0.0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) {
            const float u = 1.0f - (x + 0.5f) / 64.0f, v = 1.0f - (y + 0.5f) / 64.0f;
            const glm::vec3 truth = s.field.normal(u, v);
            const float* p = maps.normals.at(x, y);
            // Frame (T = -X, B = +Y, N = +Z) in the unrotated setup.
            const glm::vec3 object(-p[0], p[1], p[2]);
            worst = std::max(worst, nm::test::angleDegrees(object, truth));
        }
    EXPECT_LT(worst, 0.2);
}

// On the bunny (mirrored charts, seams): the tangent-space map decoded the way a renderer does it,
// normalize(T * r + B * g + N * b) with the frames nm::computeTangentFrames gives, is the object-space map.
TEST(BakeAccuracy, TangentMapDecodesToTheObjectMapOnTheBunny) {
    NMKIT_REQUIRE_SHARED("models/bunny-low-4800.obj");
    nm::Mesh low = nm::readMesh(nm::test::sharedData("models/bunny-low-4800.obj"));
    const nm::Mesh high = nm::readMesh(nm::test::sharedData("models/stanford-bunny.obj"));
    nm::computeTangentFrames(low);
    nm::bake::BakeOptions s;
    s.width = s.height = 256;
    s.dilate = 0;
    s.space = nm::bake::Space::Object;
    const nm::bake::Maps object = nm::bake::bake(low, high, s);
    s.space = nm::bake::Space::Tangent;
    const nm::bake::Maps tangent = nm::bake::bake(low, high, s);
    const nm::bake::UvRaster raster = nm::bake::rasterizeUvs(low, 256, 256);
    std::vector<double> errors;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x < 256; ++x) {
            const nm::bake::TexelOwner& o = raster.at(x, y);
            if (o.triangle < 0 || !object.coverage[static_cast<std::size_t>(y) * 256 + x]) continue;
            const std::uint32_t* i = &low.indices[3 * static_cast<std::size_t>(o.triangle)];
            glm::vec3 t(0.0f), b(0.0f), n(0.0f);
            for (int k = 0; k < 3; ++k) {
                t += o.barycentrics[k] * glm::vec3(low.tangents[i[k]]);
                b += o.barycentrics[k] * low.bitangents[i[k]];
                n += o.barycentrics[k] * low.normals[i[k]];
            }
            const float* m = tangent.normals.at(x, y);
            const glm::vec3 decoded = t * m[0] + b * m[1] + glm::normalize(n) * m[2];
            const float* w = object.normals.at(x, y);
            errors.push_back(nm::test::angleDegrees(decoded, glm::vec3(w[0], w[1], w[2])));
        }
    ASSERT_GT(errors.size(), 30000u);
    std::sort(errors.begin(), errors.end());
    // Float rounding of the 3x3 inverse only; it grows where T and B are nearly parallel.
    EXPECT_LT(errors[errors.size() * 99 / 100], 0.05);
    EXPECT_LT(errors.back(), 0.5);
}
