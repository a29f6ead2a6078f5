#include "support/run_tool.h"

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sys/wait.h>

#include <fmt/format.h>
#include <gtest/gtest.h>

namespace nm::test {

CliResult runCommand(const std::string& commandLine, const std::filesystem::path& dir) {
    const auto outFile = dir / "stdout.txt", errFile = dir / "stderr.txt";
    const std::string command = fmt::format("{} > {} 2> {}", commandLine, quote(outFile), quote(errFile));
    const int raw = std::system(command.c_str());
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, readText(outFile), readText(errFile)};
}

CliResult runProgram(const std::string& program, const std::string& args, const std::filesystem::path& dir) {
    const std::filesystem::path binary = std::filesystem::path(NMKIT_BIN_DIR) / program;
    if (!std::filesystem::exists(binary)) {
        ADD_FAILURE() << binary << " is missing: build it before the tests";
        return {-1, "", ""};
    }
    return runCommand(quote(binary) + " " + args, dir);
}

std::string quote(const std::filesystem::path& path) { return fmt::format("'{}'", path.string()); }

std::string readText(const std::filesystem::path& path) {
    std::ifstream in(path);
    return {std::istreambuf_iterator<char>(in), {}};
}

std::vector<char> readBytes(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), {}};
}

bool haveXvfb() { return std::system("command -v xvfb-run >/dev/null && command -v xdotool >/dev/null") == 0; }

bool onCi() {
    const char* ci = std::getenv("CI");
    return ci && (std::string(ci) == "true" || std::string(ci) == "1");
}

}  // namespace nm::test
