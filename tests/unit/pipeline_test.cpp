
#include <gtest/gtest.h>

#include "io/gltf.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "support/procedural.h"
#include "support/run_tool.h"
#include "support/test_data.h"

TEST(Pipeline, HighPolySphereBecomesAGltfAssetWithMaps) {
    auto dir = nm::test::scratchDir();
    nm::writeMesh(dir / "high.ply", nm::test::uvSphere(64, 32, false));
    const auto run = nm::test::runNmkit("pipeline " + nm::test::quote(dir / "high.ply") + " -o " +
                                            nm::test::quote(dir / "ball.gltf") +
                                            " --triangles 300 --size 128 --padding 2 --occlusion 8 --bent --json",
                                        dir);
    ASSERT_EQ(run.status, 0) << run.output();
    nm::GltfMaterialMaps maps;
    const nm::Mesh asset = nm::readGltf(dir / "ball.gltf", &maps);
    EXPECT_LE(asset.triangleCount(), 300u);
    EXPECT_TRUE(asset.hasUvs());
    EXPECT_TRUE(asset.hasTangentFrames()) << "the export carries MikkTSpace tangents";
    ASSERT_TRUE(maps.normalTexture && maps.occlusionTexture);
    EXPECT_EQ(*maps.normalTexture, "ball_normal.png");
    EXPECT_EQ(*maps.occlusionTexture, "ball_occlusion.png");
    const nm::Image normal = nm::readImage(dir / *maps.normalTexture);
    EXPECT_EQ(normal.width, 128);
    EXPECT_EQ(nm::readImage(dir / *maps.occlusionTexture).width, 128);
    EXPECT_TRUE(std::filesystem::exists(dir / "ball_bent.png"));
    // A sphere baked onto its own simplification: tangent-space normals stay close to +Z, so the
    // mean blue channel of the covered texels is near 1.
    double blue = 0.0;
    int covered = 0;
    for (int y = 0; y < normal.height; ++y)
        for (int x = 0; x < normal.width; ++x) {
            const float* p = normal.at(x, y);
            blue += p[2];
            ++covered;
        }
    EXPECT_GT(blue / covered, 0.95);
    const std::string& json = run.stdoutText;
    for (const char* stage : {"\"simplify\"", "\"unwrap\"", "\"bake\"", "\"export\"", "\"total\""})
        EXPECT_NE(json.find(stage), std::string::npos) << json;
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
