// `nmkit convert` run as a program: round trips through the extended OBJ and clean failure.
#include <algorithm>
#include <bit>
#include <fstream>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "geometry/mikktspace_tangents.h"
#include "io/nmf.h"
#include "io/obj.h"
#include "support/run_tool.h"
#include "support/test_data.h"

namespace {

using nm::test::quote;
using nm::test::readBytes;
using nm::test::runNmkit;

// The corners of every triangle (position, normal, uv bits), independent of vertex numbering.
std::vector<std::uint32_t> cornerBits(const nm::Mesh& m) {
    std::vector<std::uint32_t> bits;
    for (std::uint32_t v : m.indices) {
        for (int c = 0; c < 3; ++c) bits.push_back(std::bit_cast<std::uint32_t>(m.positions[v][c]));
        for (int c = 0; c < 3; ++c) bits.push_back(std::bit_cast<std::uint32_t>(m.normals[v][c]));
        for (int c = 0; c < 2; ++c) bits.push_back(std::bit_cast<std::uint32_t>(m.uvs[v][c]));
    }
    return bits;
}

}  // namespace

TEST(Convert, NmfToObjToNmfIsByteIdentical) {
    NMKIT_REQUIRE_SHARED("ati/CarLow.nmf");
    const auto source = nm::test::sharedData("ati/CarLow.nmf");
    const auto dir = nm::test::scratchDir();
    const auto toObj = runNmkit(fmt::format("convert {} {}", quote(source), quote(dir / "car.obj")), dir);
    ASSERT_EQ(toObj.status, 0) << toObj.output();
    nm::Mesh obj = nm::readObj(dir / "car.obj");
    EXPECT_TRUE(obj.hasTangentFrames()) << "an OBJ output carries vx frames";
    EXPECT_EQ(cornerBits(obj), cornerBits(nm::readNmf(source))) << "positions, normals and uvs kept exactly";

    const auto back = runNmkit(fmt::format("convert {} {}", quote(dir / "car.obj"), quote(dir / "car.nmf")), dir);
    ASSERT_EQ(back.status, 0) << back.output();
    EXPECT_EQ(readBytes(dir / "car.nmf"), readBytes(source));
}

TEST(Convert, ObjToObjIsExact) {
    NMKIT_REQUIRE_SHARED("models/bunny-low-4800.obj");
    const auto source = nm::test::sharedData("models/bunny-low-4800.obj");
    const auto dir = nm::test::scratchDir();
    // Plain: the same mesh comes back bit for bit, vertex for vertex (the OBJ writer's round trip on real data).
    const auto plain = runNmkit(fmt::format("convert {} {} --no-tangents", quote(source), quote(dir / "plain.obj")), dir);
    ASSERT_EQ(plain.status, 0) << plain.output();
    const nm::Mesh original = nm::readObj(source), copy = nm::readObj(dir / "plain.obj");
    EXPECT_FALSE(copy.hasTangentFrames());
    EXPECT_EQ(copy.vertexCount(), original.vertexCount());
    EXPECT_EQ(copy.indices, original.indices);
    EXPECT_EQ(cornerBits(copy), cornerBits(original));

    // With frames: computed once, then kept, so converting the result again changes no byte.
    const auto framed = runNmkit(fmt::format("convert {} {}", quote(source), quote(dir / "framed.obj")), dir);
    ASSERT_EQ(framed.status, 0) << framed.output();
    EXPECT_EQ(cornerBits(nm::readObj(dir / "framed.obj")), cornerBits(original));
    const auto again = runNmkit(fmt::format("convert {} {}", quote(dir / "framed.obj"), quote(dir / "again.obj")), dir);
    ASSERT_EQ(again.status, 0) << again.output();
    EXPECT_EQ(readBytes(dir / "again.obj"), readBytes(dir / "framed.obj"));
}

TEST(Convert, MikkTSpaceModeWritesMikkTSpaceFrames) {
    NMKIT_REQUIRE_SHARED("models/bunny-low-4800.obj");
    const auto source = nm::test::sharedData("models/bunny-low-4800.obj");
    const auto dir = nm::test::scratchDir();
    const auto run =
        runNmkit(fmt::format("convert {} {} --tangents mikktspace", quote(source), quote(dir / "mikk.obj")), dir);
    ASSERT_EQ(run.status, 0) << run.output();
    nm::Mesh expected = nm::readObj(source);
    nm::computeMikkTSpaceTangents(expected);
    const nm::Mesh written = nm::readObj(dir / "mikk.obj");
    // The file says whose frames they are, and keeps saying it when rewritten.
    EXPECT_EQ(written.tangentConvention, nm::TangentConvention::MikkTSpace);
    nm::writeObj(dir / "again.obj", written);
    EXPECT_EQ(readBytes(dir / "again.obj"), readBytes(dir / "mikk.obj"));
    const auto nmkitRun = runNmkit(fmt::format("convert {} {}", quote(source), quote(dir / "nmkit.obj")), dir);
    ASSERT_EQ(nmkitRun.status, 0) << nmkitRun.output();
    EXPECT_EQ(nm::readObj(dir / "nmkit.obj").tangentConvention, nm::TangentConvention::Nmkit);
    ASSERT_EQ(written.indices.size(), expected.indices.size());
    // Per corner: the OBJ writer renumbers vertices in first-use order.
    for (std::size_t i = 0; i < written.indices.size(); ++i) {
        const glm::vec4 got = written.tangents[written.indices[i]], want = expected.tangents[expected.indices[i]];
        ASSERT_LT(glm::length(glm::vec3(got) - glm::vec3(want)), 1e-6f) << "corner " << i;
        ASSERT_EQ(got.w, want.w) << "corner " << i;
    }
    const auto bad = runNmkit(fmt::format("convert {} {} --tangents lengyel", quote(source), quote(dir / "x.obj")), dir);
    EXPECT_NE(bad.status, 0);
    EXPECT_NE(bad.output().find("expected nmkit or mikktspace"), std::string::npos) << bad.output();
    EXPECT_FALSE(std::filesystem::exists(dir / "x.obj"));
}

TEST(Convert, ComputesMissingNormals) {
    const auto dir = nm::test::scratchDir();
    std::ofstream(dir / "in.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    const auto run = runNmkit(fmt::format("convert {} {}", quote(dir / "in.obj"), quote(dir / "out.nmf")), dir);
    ASSERT_EQ(run.status, 0) << run.output();
    nm::Mesh m = nm::readNmf(dir / "out.nmf");
    ASSERT_EQ(m.vertexCount(), 3u);
    for (const glm::vec3& n : m.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
}

TEST(Convert, BadInputFailsAndLeavesNoOutput) {
    const auto dir = nm::test::scratchDir();
    std::ofstream(dir / "bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n";
    for (const char* out : {"out.nmf", "out.obj"}) {
        const auto run = runNmkit(fmt::format("convert {} {}", quote(dir / "bad.obj"), quote(dir / out)), dir);
        EXPECT_NE(run.status, 0) << run.output();
        EXPECT_NE(run.output().find((dir / "bad.obj").string() + ":4:"), std::string::npos) << run.output();
    }
    const auto missing = runNmkit(fmt::format("convert {} {}", quote(dir / "absent.nmf"), quote(dir / "out.obj")), dir);
    EXPECT_NE(missing.status, 0);
    EXPECT_NE(missing.output().find("absent.nmf"), std::string::npos) << missing.output();
    const auto unknown = runNmkit(fmt::format("convert {} {}", quote(dir / "bad.obj"), quote(dir / "out.xyz")), dir);
    EXPECT_NE(unknown.status, 0);
    // Nothing but the input is left: no output, no temporary file.
    std::vector<std::string> left;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) left.push_back(entry.path().filename());
    std::sort(left.begin(), left.end());
    EXPECT_EQ(left, (std::vector<std::string>{"bad.obj", "stderr.txt", "stdout.txt"}));
}

TEST(Convert, HelpAndUsageErrors) {
    const auto dir = nm::test::scratchDir();
    const auto help = runNmkit("convert --help", dir);
    EXPECT_EQ(help.status, 0);
    EXPECT_NE(help.output().find("--no-tangents"), std::string::npos) << help.output();
    const auto noArgs = runNmkit("convert", dir);
    EXPECT_NE(noArgs.status, 0);
    EXPECT_NE(noArgs.output().find("missing argument IN"), std::string::npos) << noArgs.output();
}
