// `nmkit convert` run as a program: round trips through the extended OBJ and clean failure.
#include <bit>
#include <cstdlib>
#include <fstream>
#include <sys/wait.h>

#include <fmt/format.h>
#include <gtest/gtest.h>

#include "geometry/mikktspace_tangents.h"
#include "io/nmf.h"
#include "io/obj.h"
#include "support/test_data.h"

namespace {

struct ToolRun {
    int exitCode;
    std::string output;  // stdout and stderr together
};

ToolRun nmkit(const std::string& arguments, const std::filesystem::path& dir) {
    const std::filesystem::path binary = std::filesystem::path(NMKIT_BIN_DIR) / "nmkit";
    if (!std::filesystem::exists(binary)) {
        ADD_FAILURE() << binary << " is missing: build the nmkit target before the tests";
        return {-1, ""};
    }
    const auto log = dir / "nmkit.log";
    const std::string command = fmt::format("'{}' {} > '{}' 2>&1", binary.string(), arguments, log.string());
    const int status = std::system(command.c_str());
    std::ifstream in(log);
    std::string output((std::istreambuf_iterator<char>(in)), {});
    std::filesystem::remove(log);
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

std::string quote(const std::filesystem::path& p) { return fmt::format("'{}'", p.string()); }

std::vector<char> bytesOf(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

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
    ToolRun toObj = nmkit(fmt::format("convert {} {}", quote(source), quote(dir / "car.obj")), dir);
    ASSERT_EQ(toObj.exitCode, 0) << toObj.output;
    nm::Mesh obj = nm::readObj(dir / "car.obj");
    EXPECT_TRUE(obj.hasTangentFrames()) << "an OBJ output carries vx frames";
    EXPECT_EQ(cornerBits(obj), cornerBits(nm::readNmf(source))) << "positions, normals and uvs kept exactly";

    ToolRun back = nmkit(fmt::format("convert {} {}", quote(dir / "car.obj"), quote(dir / "car.nmf")), dir);
    ASSERT_EQ(back.exitCode, 0) << back.output;
    EXPECT_EQ(bytesOf(dir / "car.nmf"), bytesOf(source));
}

TEST(Convert, ObjToObjIsExact) {
    NMKIT_REQUIRE_SHARED("models/bunny-low-4800.obj");
    const auto source = nm::test::sharedData("models/bunny-low-4800.obj");
    const auto dir = nm::test::scratchDir();
    // Plain: the same mesh comes back bit for bit.
    ToolRun plain = nmkit(fmt::format("convert {} {} --no-tangents", quote(source), quote(dir / "plain.obj")), dir);
    ASSERT_EQ(plain.exitCode, 0) << plain.output;
    const nm::Mesh original = nm::readObj(source), copy = nm::readObj(dir / "plain.obj");
    EXPECT_FALSE(copy.hasTangentFrames());
    EXPECT_EQ(copy.indices, original.indices);
    EXPECT_EQ(cornerBits(copy), cornerBits(original));

    // With frames: computed once, then kept, so converting the result again changes no byte.
    ToolRun framed = nmkit(fmt::format("convert {} {}", quote(source), quote(dir / "framed.obj")), dir);
    ASSERT_EQ(framed.exitCode, 0) << framed.output;
    EXPECT_EQ(cornerBits(nm::readObj(dir / "framed.obj")), cornerBits(original));
    ToolRun again = nmkit(fmt::format("convert {} {}", quote(dir / "framed.obj"), quote(dir / "again.obj")), dir);
    ASSERT_EQ(again.exitCode, 0) << again.output;
    EXPECT_EQ(bytesOf(dir / "again.obj"), bytesOf(dir / "framed.obj"));
}

TEST(Convert, MikkTSpaceModeWritesMikkTSpaceFrames) {
    NMKIT_REQUIRE_SHARED("models/bunny-low-4800.obj");
    const auto source = nm::test::sharedData("models/bunny-low-4800.obj");
    const auto dir = nm::test::scratchDir();
    ToolRun run =
        nmkit(fmt::format("convert {} {} --tangents mikktspace", quote(source), quote(dir / "mikk.obj")), dir);
    ASSERT_EQ(run.exitCode, 0) << run.output;
    nm::Mesh expected = nm::readObj(source);
    nm::computeMikkTSpaceTangents(expected);
    const nm::Mesh written = nm::readObj(dir / "mikk.obj");
    ASSERT_EQ(written.indices.size(), expected.indices.size());
    // Per corner: the OBJ writer renumbers vertices in first-use order.
    for (std::size_t i = 0; i < written.indices.size(); ++i) {
        const glm::vec4 got = written.tangents[written.indices[i]], want = expected.tangents[expected.indices[i]];
        ASSERT_LT(glm::length(glm::vec3(got) - glm::vec3(want)), 1e-6f) << "corner " << i;
        ASSERT_EQ(got.w, want.w) << "corner " << i;
    }
    ToolRun bad = nmkit(fmt::format("convert {} {} --tangents lengyel", quote(source), quote(dir / "x.obj")), dir);
    EXPECT_NE(bad.exitCode, 0);
    EXPECT_NE(bad.output.find("expected nmkit or mikktspace"), std::string::npos) << bad.output;
    EXPECT_FALSE(std::filesystem::exists(dir / "x.obj"));
}

TEST(Convert, ComputesMissingNormals) {
    const auto dir = nm::test::scratchDir();
    std::ofstream(dir / "in.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    ToolRun run = nmkit(fmt::format("convert {} {}", quote(dir / "in.obj"), quote(dir / "out.nmf")), dir);
    ASSERT_EQ(run.exitCode, 0) << run.output;
    nm::Mesh m = nm::readNmf(dir / "out.nmf");
    ASSERT_EQ(m.vertexCount(), 3u);
    for (const glm::vec3& n : m.normals) EXPECT_EQ(n, glm::vec3(0, 0, 1));
}

TEST(Convert, BadInputFailsAndLeavesNoOutput) {
    const auto dir = nm::test::scratchDir();
    std::ofstream(dir / "bad.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n";
    for (const char* out : {"out.nmf", "out.obj"}) {
        ToolRun run = nmkit(fmt::format("convert {} {}", quote(dir / "bad.obj"), quote(dir / out)), dir);
        EXPECT_NE(run.exitCode, 0) << run.output;
        EXPECT_NE(run.output.find((dir / "bad.obj").string() + ":4:"), std::string::npos) << run.output;
    }
    ToolRun missing = nmkit(fmt::format("convert {} {}", quote(dir / "absent.nmf"), quote(dir / "out.obj")), dir);
    EXPECT_NE(missing.exitCode, 0);
    EXPECT_NE(missing.output.find("absent.nmf"), std::string::npos) << missing.output;
    ToolRun unknown = nmkit(fmt::format("convert {} {}", quote(dir / "bad.obj"), quote(dir / "out.xyz")), dir);
    EXPECT_NE(unknown.exitCode, 0);
    // Nothing but the input is left: no output, no temporary file.
    std::vector<std::string> left;
    for (const auto& entry : std::filesystem::directory_iterator(dir)) left.push_back(entry.path().filename());
    EXPECT_EQ(left, std::vector<std::string>{"bad.obj"});
}

TEST(Convert, HelpAndUsageErrors) {
    const auto dir = nm::test::scratchDir();
    ToolRun help = nmkit("convert --help", dir);
    EXPECT_EQ(help.exitCode, 0);
    EXPECT_NE(help.output.find("--no-tangents"), std::string::npos) << help.output;
    ToolRun noArgs = nmkit("convert", dir);
    EXPECT_NE(noArgs.exitCode, 0);
    EXPECT_NE(noArgs.output.find("missing argument IN"), std::string::npos) << noArgs.output;
}
