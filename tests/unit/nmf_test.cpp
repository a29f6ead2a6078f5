#include <cstring>
#include <fstream>

#include <gtest/gtest.h>

#include "core/error.h"
#include "io/nmf.h"
#include "support/test_data.h"
#include "support/shared.h"

namespace {

std::vector<char> bytesOf(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

void writeBytes(const std::filesystem::path& p, const std::vector<char>& bytes) {
    std::ofstream(p, std::ios::binary).write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string errorOf(const std::filesystem::path& p) {
    return nm::test::errorOf([&] { nm::readNmf(p); });
}

}  // namespace

TEST(Nmf, ReadsAtiSamplesWithTheirTriangleCounts) {
    NMKIT_REQUIRE_SHARED("ati/CarLow.nmf");
    EXPECT_EQ(nm::readNmf(nm::test::sharedData("ati/AddedBumpL.nmf")).triangleCount(), 128u);
    EXPECT_EQ(nm::readNmf(nm::test::sharedData("ati/AddedBumpH.nmf")).triangleCount(), 32768u);
    nm::Mesh car = nm::readNmf(nm::test::sharedData("ati/CarLow.nmf"));
    EXPECT_EQ(car.triangleCount(), 2546u);
    EXPECT_LT(car.vertexCount(), 3 * 2546u) << "identical corners should be welded";
}

TEST(Nmf, RewriteIsByteIdentical) {
    NMKIT_REQUIRE_SHARED("ati/CarLow.nmf");
    auto dir = nm::test::scratchDir();
    for (const char* name : {"ati/AddedBumpL.nmf", "ati/AddedBumpH.nmf", "ati/CarLow.nmf"}) {
        auto source = nm::test::sharedData(name);
        auto copy = dir / source.filename();
        nm::writeNmf(copy, nm::readNmf(source));
        EXPECT_EQ(bytesOf(copy), bytesOf(source)) << name;
    }
}

TEST(Nmf, TruncatedFileNamesFileAndOffset) {
    NMKIT_REQUIRE_SHARED("ati/AddedBumpL.nmf");
    auto bytes = bytesOf(nm::test::sharedData("ati/AddedBumpL.nmf"));
    bytes.resize(bytes.size() - 10);
    auto path = nm::test::scratchDir() / "truncated.nmf";
    writeBytes(path, bytes);
    std::string message = errorOf(path);
    EXPECT_NE(message.find("truncated.nmf"), std::string::npos) << message;
    EXPECT_NE(message.find("byte offset"), std::string::npos) << message;
}

TEST(Nmf, AbsurdTriangleCountIsRejectedWithoutAllocating) {
    std::vector<char> bytes;
    auto put = [&](const void* p, std::size_t n) { bytes.insert(bytes.end(), (const char*)p, (const char*)p + n); };
    std::int32_t nmfSize = 8 + 4, trisSize = 4, count = 0x7fffffff;
    put("NMF ", 4); put(&nmfSize, 4); put("TRIS", 4); put(&trisSize, 4); put(&count, 4);
    auto path = nm::test::scratchDir() / "absurd.nmf";
    writeBytes(path, bytes);
    std::string message = errorOf(path);
    EXPECT_NE(message.find("triangle count 2147483647"), std::string::npos) << message;
}
