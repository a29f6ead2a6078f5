// nmkit: one executable, one subcommand per job (convert, render, bake, ...).
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "command.h"
#include "core/error.h"

namespace nm::cli {

static std::vector<Command>& commands() {
    static std::vector<Command> all;
    return all;
}

bool registerCommand(const Command& command) {
    commands().push_back(command);
    return true;
}

}  // namespace nm::cli

static void printUsage() {
    auto all = nm::cli::commands();
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) { return std::strcmp(a.name, b.name) < 0; });
    std::printf("usage: nmkit COMMAND [options]   (nmkit COMMAND --help for details)\n\ncommands:\n");
    for (const auto& c : all) std::printf("  %-10s %s\n", c.name, c.summary);
}

int main(int argc, char** argv) {
    if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
        printUsage();
        return argc < 2 ? 2 : 0;
    }
    for (const auto& c : nm::cli::commands()) {
        if (std::strcmp(c.name, argv[1]) != 0) continue;
        std::string program = std::string("nmkit ") + c.name;
        std::vector<char*> args(argv + 1, argv + argc);
        args[0] = program.data();
        try {
            return c.run(static_cast<int>(args.size()), args.data());
        } catch (const nm::Error& e) {
            std::fprintf(stderr, "error: %s\n", e.what());
            return 1;
        } catch (const std::exception& e) {
            std::fprintf(stderr, "error: %s\n", e.what());
            return 1;
        }
    }
    std::fprintf(stderr, "error: unknown command '%s'\n\n", argv[1]);
    printUsage();
    return 2;
}
