#pragma once
// Runs the real bopt-gmm binary for the integration suites and checks the
// CLI's error contract (exit code and exactly one prefixed stderr line).

#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "adapters/temp_dir.h"

namespace boptgmm::testing {

inline const std::string kBoptGmmBinary = std::string(BOPTGMM_BINARY_DIR) + "/bin/bopt-gmm";

struct CliOutcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

/// Runs `bopt-gmm <args>` with `dir` as working directory and no stdin.
inline CliOutcome RunCli(const TempDir& dir, const std::string& args) {
  const std::string out_file = (dir / ".stdout").string();
  const std::string err_file = (dir / ".stderr").string();
  const std::string command = "cd '" + dir.path().string() + "' && '" + kBoptGmmBinary + "' " +
                              args + " > '" + out_file + "' 2> '" + err_file + "' < /dev/null";
  const int status = std::system(command.c_str());
  CliOutcome outcome;
  outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  outcome.out = ReadText(out_file);
  outcome.err = ReadText(err_file);
  std::filesystem::remove(out_file);
  std::filesystem::remove(err_file);
  return outcome;
}

inline int CountLines(const std::string& text) {
  return static_cast<int>(std::count(text.begin(), text.end(), '\n'));
}

/// A failure: the exit code, and exactly one stderr line with the command's
/// prefix containing `part`.
inline void CheckFails(const CliOutcome& outcome, int code, const std::string& command,
                       const std::string& part) {
  INFO("stderr: " << outcome.err);
  CHECK(outcome.exit_code == code);
  CHECK(CountLines(outcome.err) == 1);
  CHECK(outcome.err.rfind("bopt-gmm " + command + ": error: ", 0) == 0);
  CHECK(outcome.err.find(part) != std::string::npos);
}

}  // namespace boptgmm::testing
