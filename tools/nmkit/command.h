#pragma once
// Subcommands register themselves at static-initialisation time; main() dispatches by name.
// Each subcommand lives in its own cmd_*.cpp file.
#include <string>

namespace nm::cli {

struct Command {
    const char* name;
    const char* summary;
    int (*run)(int argc, char** argv);  // argv[0] is "nmkit NAME"
};

bool registerCommand(const Command& command);

}  // namespace nm::cli

#define NMKIT_COMMAND(name, summary, fn) \
    static const bool nmkit_registered_##fn = ::nm::cli::registerCommand({name, summary, fn})
