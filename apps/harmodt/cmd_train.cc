// harmodt train (being written).
#include "commands.h"

namespace harmodt::cli {
void AddTrainCommand(CLI::App& app) { app.add_subcommand("train", "train (in progress)"); }
}  // namespace harmodt::cli
