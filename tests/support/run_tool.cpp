#include "support/run_tool.h"

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sys/wait.h>

#include <fmt/format.h>

namespace nm::test {

CliResult runNmkit(const std::string& args, const std::filesystem::path& dir) {
    const auto errFile = dir / "stderr.txt";
    const std::string command =
        fmt::format("'{}/nmkit' {} > /dev/null 2> '{}'", NMKIT_BIN_DIR, args, errFile.string());
    const int raw = std::system(command.c_str());
    std::ifstream in(errFile);
    std::string text((std::istreambuf_iterator<char>(in)), {});
    return {WIFEXITED(raw) ? WEXITSTATUS(raw) : -1, text};
}

}  // namespace nm::test
