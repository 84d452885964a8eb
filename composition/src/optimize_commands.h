#pragma once
// The main job's sub-commands (optimize_command.cc). Same contract as
// commands.h: argv[0] is the command name, the result is the exit code
// (130 when a run was interrupted by Ctrl-C or SIGTERM).

namespace boptgmm::cli {

/// `optimize [options]`: improve a policy on a simulated task into a SQLite store.
int RunOptimize(int argc, char** argv);
/// `resume --run NAME [--db FILE]`: continue a stored run exactly where it stopped.
int RunResume(int argc, char** argv);
/// `graph [optimize options]`: the optimize command's component graph as DOT.
int RunGraph(int argc, char** argv);

}  // namespace boptgmm::cli
