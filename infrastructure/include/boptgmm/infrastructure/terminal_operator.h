#pragma once
/// @file
/// The operator of a real cell at a terminal: "reset the scene and press
/// Enter", and what to do after an aborted episode — ask the person, retry
/// by itself (a cell that recovers on its own, or the simulated robot), or
/// stop the run (resumable).

#include <istream>
#include <map>
#include <ostream>
#include <string>
#include <string_view>

#include "boptgmm/application/ports/cell_operator.h"

namespace boptgmm {

/// What happens after an aborted episode.
enum class FaultPolicy {
  /// Ask: "fix it and press Enter, or q to stop the run".
  kAsk,
  /// Say so and run the episode again, at most max_retries times in a row
  /// for one episode; then stop the run.
  kRetry,
  /// Say so and stop the run.
  kStop,
};

/// "ask", "retry", "stop".
std::string_view ToString(FaultPolicy policy);
/// The inverse of ToString. @throws InvalidArgument for any other text,
/// listing the known ones.
FaultPolicy FaultPolicyFromString(std::string_view text);

/// Options of TerminalOperator.
struct TerminalOperatorOptions {
  FaultPolicy on_fault = FaultPolicy::kAsk;
  /// Retries of one episode in a row under kRetry before the run stops (>= 1).
  int max_retries = 5;

  bool IsValid(std::string* error) const;
};

/// A CellOperator over a text stream pair (std::cin / std::cerr). Answers:
/// an empty line (Enter) continues, "q" (or "quit", "stop") stops the run;
/// anything else asks again. End of input (a closed terminal, Ctrl-D, a
/// signal interrupting the read) stops the run, which stays resumable. Not
/// copyable or movable; calls must not overlap (the episode runner
/// serialises them).
class TerminalOperator final : public CellOperator {
 public:
  /// `in` and `out` must outlive the operator.
  /// @throws InvalidArgument for invalid options.
  TerminalOperator(std::istream& in, std::ostream& out, TerminalOperatorOptions options);

 private:
  OperatorDecision DoResetScene(const OperatorPrompt& prompt) override;
  OperatorDecision DoEpisodeAborted(const OperatorPrompt& prompt) override;
  // Prompts until an answer: Enter → continue, q → stop, end of input → stop.
  OperatorDecision Ask(const std::string& question);

  std::istream& in_;
  std::ostream& out_;
  TerminalOperatorOptions options_;
  // Aborts in a row per (cell, episode), for kRetry.
  std::map<std::string, int> retries_;
};

}  // namespace boptgmm
