// harmodt masks (being written).
#include "commands.h"

namespace harmodt::cli {
void AddMasksCommand(CLI::App& app) { app.add_subcommand("masks", "masks (in progress)"); }
}  // namespace harmodt::cli
