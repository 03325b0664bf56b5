// `harmodt train --nproc N`: starts N local ranks of the same command (this executable, the same
// arguments) with RANK, WORLD_SIZE, LOCAL_RANK, LOCAL_WORLD_SIZE, MASTER_ADDR=127.0.0.1 and a free
// MASTER_PORT (or the one in the environment), and waits for them. When a rank fails (an exit code
// other than 0, or a signal) the launcher says which rank and how, stops the others (SIGTERM, then
// SIGKILL after a grace period) and returns that rank's exit code (128 + the signal for a signal).
// Ctrl-C reaches every rank, which stop together with a checkpoint.
#pragma once
#include <string>
#include <vector>

namespace harmodt::dist {

// Runs `args` (argv without the program name; --nproc already removed) as `nproc` ranks of
// /proc/self/exe. Returns the job's exit code.
int LaunchLocal(int nproc, const std::vector<std::string>& args);

// A TCP port on 127.0.0.1 that was free a moment ago (bound to port 0, then released).
int FreePort();

// For a command's `--nproc N`: when N > 1 and no launcher started this process (RANK unset), runs
// this command as N local ranks (its arguments from /proc/self/cmdline, without --nproc) and
// returns true once they all succeeded (CommandFailed with the failed rank's code otherwise); the
// caller then returns. Returns false when this process is a rank or the only process. `world` is
// WORLD_SIZE when a launcher set it: --nproc must then agree with it (or be 1).
bool LaunchIfAsked(int nproc, bool launched, int world);

}  // namespace harmodt::dist
