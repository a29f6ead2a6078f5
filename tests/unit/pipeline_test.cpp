// nmkit pipeline as a program: the asset's maps against an in-process bake, and thread-count invariance.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "bake/baker.h"
#include "bake/uv_raster.h"
#include "geometry/normals.h"
#include "geometry/tangent_convention.h"
#include "io/gltf.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "support/procedural.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

// A torus (major radius 1, tube 0.35) with bumps the 300-triangle simplification cannot keep, so the
// normal map has to carry them, and with an inner side that the ring's far side occludes.
nm::Mesh bumpyTorus() {
    nm::Mesh m = nm::test::torus(96, 48, 0.35f);
    for (glm::vec3& p : m.positions) {
        const glm::vec3 core = glm::normalize(glm::vec3(p.x, p.y, 0.0f));
        const glm::vec3 out = glm::normalize(p - core);
        const float around = std::atan2(p.y, p.x), tube = std::atan2(out.z, glm::dot(out, core));
        p += 0.04f * std::cos(12.0f * around) * std::cos(6.0f * tube) * out;
    }
    nm::computeSmoothNormals(m);
    return m;
}

glm::vec3 decoded(const nm::Image& map, int x, int y) {
    const float* t = map.at(x, y);
    return glm::vec3(t[0], t[1], t[2]) * 2.0f - 1.0f;
}

double degreesBetween(const glm::vec3& a, const glm::vec3& b) {
    return glm::degrees(std::acos(std::clamp(double(glm::dot(glm::normalize(a), glm::normalize(b))), -1.0, 1.0)));
}

}  // namespace

TEST(Pipeline, HighPolyTorusBecomesAGltfAssetWithMaps) {
    auto dir = nm::test::scratchDir();
    nm::writeMesh(dir / "high.ply", bumpyTorus());
    const auto run = nm::test::runNmkit("pipeline " + nm::test::quote(dir / "high.ply") + " -o " +
                                            nm::test::quote(dir / "ring.gltf") +
                                            " --triangles 300 --size 128 --padding 2 --occlusion 32 --bent --json",
                                        dir);
    ASSERT_EQ(run.status, 0) << run.output();
    nm::GltfMaterialMaps maps;
    const nm::Mesh asset = nm::readGltf(dir / "ring.gltf", &maps);
    EXPECT_LE(asset.triangleCount(), 300u);
    ASSERT_TRUE(asset.hasUvs());
    ASSERT_TRUE(asset.hasTangentFrames()) << "the export carries MikkTSpace tangents";
    ASSERT_TRUE(maps.normalTexture && maps.occlusionTexture);
    EXPECT_EQ(*maps.normalTexture, "ring_normal.png");
    EXPECT_EQ(*maps.occlusionTexture, "ring_occlusion.png");
    const nm::Image normal = nm::readImage(dir / *maps.normalTexture);
    const nm::Image occlusion = nm::readImage(dir / *maps.occlusionTexture);
    const nm::Image bent = nm::readImage(dir / "ring_bent.png");
    for (const nm::Image* map : {&normal, &occlusion, &bent}) {
        ASSERT_EQ(map->width, 128);
        ASSERT_EQ(map->height, 128);
    }
    // The reference: an object-space bake of the same high-poly onto the exported low-poly, in process.
    nm::bake::BakeOptions settings;
    settings.width = settings.height = 128;
    settings.space = nm::bake::Space::Object;
    const nm::bake::Maps reference = nm::bake::bake(asset, nm::readMesh(dir / "high.ply"), settings);
    // At every texel centre inside a triangle: the map decoded as glTF does (MikkTSpace frame), the
    // bent normal, the occlusion, and which side of the ring the texel lies on.
    const nm::bake::UvRaster raster = nm::bake::rasterizeUvs(asset, 128, 128, false);
    double mapError = 0, flatError = 0, worstMapError = 0, innerOcclusion = 0, outerOcclusion = 0, innerBentTilt = 0;
    float minOcclusion = 1, worstBentLength = 0;
    int texels = 0, inner = 0, outer = 0;
    for (int y = 0; y < 128; ++y)
        for (int x = 0; x < 128; ++x) {
            const nm::bake::TexelOwner& owner = raster.at(x, y);
            if (owner.triangle < 0 || owner.distance > 0) continue;
            const std::uint32_t* corners = &asset.indices[3 * static_cast<std::size_t>(owner.triangle)];
            const nm::TangentBasis frame = nm::mikkTSpaceBasis(asset, corners, owner.barycentrics);
            const glm::vec3 m = decoded(normal, x, y);
            const glm::vec3 truth(reference.normals.at(x, y)[0], reference.normals.at(x, y)[1], reference.normals.at(x, y)[2]);
            const double error = degreesBetween(m.x * frame.tangent + m.y * frame.bitangent + m.z * frame.normal, truth);
            mapError += error;
            worstMapError = std::max(worstMapError, error);
            flatError += degreesBetween(frame.normal, truth);  // what an unbaked (flat) map would give
            worstBentLength = std::max(worstBentLength, std::abs(glm::length(decoded(bent, x, y)) - 1.0f));
            const float o = occlusion.at(x, y)[0];
            minOcclusion = std::min(minOcclusion, o);
            glm::vec3 p(0.0f);
            for (int k = 0; k < 3; ++k) p += owner.barycentrics[k] * asset.positions[corners[k]];
            if (glm::length(glm::vec2(p)) < 0.85f) {  // the tube's side facing the hole
                innerOcclusion += o;
                innerBentTilt += degreesBetween(decoded(bent, x, y), m);
                ++inner;
            } else if (glm::length(glm::vec2(p)) > 1.15f) {
                outerOcclusion += o;
                ++outer;
            }
            ++texels;
        }
    ASSERT_GT(texels, 128 * 128 / 4);
    ASSERT_GT(inner, texels / 10);
    ASSERT_GT(outer, texels / 10);
    std::printf("  %d texels: map %.3f deg mean (worst %.2f), flat map %.2f deg; occlusion min %.3f, inner %.3f, "
                "outer %.3f; bent normals tilt %.2f deg on the inner side\n",
                texels, mapError / texels, worstMapError, flatError / texels, minOcclusion, innerOcclusion / inner,
                outerOcclusion / outer, innerBentTilt / inner);
    // The 8-bit map decodes to the object-space bake within its rounding (up to ~0.45 deg a texel;
    // measured 0.17 deg mean, 0.37 worst).
    EXPECT_LT(mapError / texels, 0.5);
    EXPECT_LT(worstMapError, 1.0);
    EXPECT_GT(flatError / texels, 5.0) << "the bumps must be in the map, or the comparison proves nothing";
    // The far side of the ring darkens the inner side; bent normals lean out of the hole there.
    EXPECT_LT(minOcclusion, 0.7f);
    EXPECT_LT(innerOcclusion / inner, outerOcclusion / outer - 0.1);
    EXPECT_LT(worstBentLength, 0.02f) << "unit bent normals, give or take 8-bit rounding";
    EXPECT_GT(innerBentTilt / inner, 5.0);
    const nlohmann::json stages = nlohmann::json::parse(run.stdoutText);
    for (const char* stage : {"read", "simplify", "unwrap", "tangents", "bake", "maps", "export", "total"})
        EXPECT_TRUE(stages.contains(stage)) << run.stdoutText;
}

// --threads reaches every stage and changes nothing in the asset: the same bytes on one thread and two.
TEST(Pipeline, ThreadCountLeavesTheAssetByteForByte) {
    const auto dir = nm::test::scratchDir();
    nm::writeMesh(dir / "high.ply", nm::test::uvSphere(96, 48, false));
    for (const char* threads : {"1", "2"}) {
        std::filesystem::create_directories(dir / threads);
        const auto run = nm::test::runNmkit("pipeline " + nm::test::quote(dir / "high.ply") + " -o " +
                                                nm::test::quote(dir / threads / "ball.gltf") +
                                                " --triangles 400 --size 128 --occlusion 16 --bent --threads " + threads,
                                            dir);
        ASSERT_EQ(run.status, 0) << run.output();
    }
    for (const char* file : {"ball.gltf", "ball.bin", "ball_normal.png", "ball_occlusion.png", "ball_bent.png"}) {
        const std::vector<char> one = nm::test::readBytes(dir / "1" / file);
        EXPECT_FALSE(one.empty()) << file;
        EXPECT_EQ(one, nm::test::readBytes(dir / "2" / file)) << file;
    }
    const auto bad = nm::test::runNmkit("pipeline " + nm::test::quote(dir / "high.ply") + " -o x.gltf --threads 0", dir);
    EXPECT_NE(bad.status, 0);
    EXPECT_NE(bad.output().find("--threads"), std::string::npos) << bad.output();
}
