#pragma once
// Paths to the shared test data and a skip for when it is absent (CI always has it).
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

namespace nm::test {

inline std::filesystem::path sharedData(const std::string& relative) {
    return std::filesystem::path(NMKIT_SHARED_DATA) / relative;
}

// Where tests write: inside the build folder (NMKIT_BIN_DIR/../test-scratch), so two builds' suites
// (build/ and build-asan/, or two checkouts on one machine) running at once never share a folder.
// NMKIT_TEST_SCRATCH moves it (tests/isa_run.sh: one folder per ISA, since those runs overlap in time).
inline std::filesystem::path scratchRoot() {
    if (const char* root = std::getenv("NMKIT_TEST_SCRATCH"); root && *root) return root;
    return std::filesystem::path(NMKIT_BIN_DIR).parent_path() / "test-scratch";
}

// A fresh empty folder for the running test (kept afterwards for inspection).
std::filesystem::path scratchDir();

}  // namespace nm::test

#define NMKIT_REQUIRE_SHARED(relative)                                                   \
    do {                                                                                 \
        if (!std::filesystem::exists(::nm::test::sharedData(relative)))                  \
            GTEST_SKIP() << "shared test data not present: " << ::nm::test::sharedData(relative); \
    } while (0)
