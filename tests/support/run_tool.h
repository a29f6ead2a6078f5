#pragma once
// Runs build/bin/nmkit as a program, as a user would, and captures its exit status and stderr.
#include <filesystem>
#include <string>

namespace nm::test {

struct CliResult {
    int status;  // exit code, -1 when the process did not exit normally
    std::string stderrText;
};

// `args` are passed through the shell as written; stderr goes to a file in `dir`.
CliResult runNmkit(const std::string& args, const std::filesystem::path& dir);

}  // namespace nm::test
