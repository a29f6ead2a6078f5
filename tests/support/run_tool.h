#pragma once
// Runs the project's programs as a user would, and captures the exit status and the output.
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace nm::test {

struct CliResult {
    int status;  // exit code, -1 when the process did not exit normally
    std::string stdoutText;
    std::string stderrText;
    std::string output() const { return stdoutText + stderrText; }
};

// Runs `commandLine` through the shell; stdout and stderr go to files in `dir`.
CliResult runCommand(const std::string& commandLine, const std::filesystem::path& dir);

// build/bin/PROGRAM with `args` passed through the shell as written.
CliResult runProgram(const std::string& program, const std::string& args, const std::filesystem::path& dir);
inline CliResult runNmkit(const std::string& args, const std::filesystem::path& dir) { return runProgram("nmkit", args, dir); }

// A path in single quotes for a shell command line.
std::string quote(const std::filesystem::path& path);

std::string readText(const std::filesystem::path& path);
std::vector<char> readBytes(const std::filesystem::path& path);

// Whether the window tests can run: xvfb-run and xdotool are installed.
bool haveXvfb();

// Whether this is a CI run (CI=true or CI=1): there a missing tool is a failure, not a skip.
bool onCi();

}  // namespace nm::test

// Skips the window test when xvfb-run or xdotool is missing, except on CI, where that fails it
// (a CI machine without them would otherwise pass every window test by skipping it).
#define NMKIT_REQUIRE_XVFB()                                                                          \
    do {                                                                                              \
        if (!::nm::test::haveXvfb()) {                                                                \
            if (::nm::test::onCi()) FAIL() << "xvfb-run or xdotool not installed, and CI is set";     \
            GTEST_SKIP() << "xvfb-run or xdotool not installed";                                      \
        }                                                                                             \
    } while (0)
