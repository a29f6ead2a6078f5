#include "support/run_tool.h"

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sys/wait.h>

#include <fmt/format.h>

namespace nm::test {

CliResult runNmkit(const std::string& args, const std::filesystem::path& dir) {
    const auto errFile = dir / "stderr.txt", outFile = dir / "stdout.txt";
    const std::string command =
        fmt::format("'{}/nmkit' {} > '{}' 2> '{}'", NMKIT_BIN_DIR, args, outFile.string(), errFile.string());
    const int raw = std::system(command.c_str());
    auto read = [](const std::filesystem::path& p) {
        std::ifstream in(p);
        return std::string((std::istreambuf_iterator<char>(in)), {});
    };
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, read(errFile), read(outFile)};
}

}  // namespace nm::test
