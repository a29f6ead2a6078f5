#pragma once
// Runs build/bin/nmkit as a program, as a user would, and captures its exit status, stderr and stdout.
#include <filesystem>
#include <string>

namespace nm::test {

struct CliResult {
    int status;  // exit code, -1 when the process did not exit normally
    std::string stderrText;
    std::string stdoutText;
};

// `args` are passed through the shell as written; stderr and stdout go to files in `dir`.
CliResult runNmkit(const std::string& args, const std::filesystem::path& dir);

}  // namespace nm::test
