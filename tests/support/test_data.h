#pragma once
// Paths to the shared test data and a skip for when it is absent (CI always has it).
#include <filesystem>

#include <gtest/gtest.h>

namespace nm::test {

inline std::filesystem::path sharedData(const std::string& relative) {
    return std::filesystem::path(NMKIT_SHARED_DATA) / relative;
}

// A fresh empty folder for the running test (kept afterwards for inspection).
std::filesystem::path scratchDir();

}  // namespace nm::test

#define NMKIT_REQUIRE_SHARED(relative)                                                   \
    do {                                                                                 \
        if (!std::filesystem::exists(::nm::test::sharedData(relative)))                  \
            GTEST_SKIP() << "shared test data not present: " << ::nm::test::sharedData(relative); \
    } while (0)
