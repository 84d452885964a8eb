#include "boptgmm/infrastructure/terminal_operator.h"

#include <string>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

constexpr FaultPolicy kPolicies[] = {FaultPolicy::kAsk, FaultPolicy::kRetry, FaultPolicy::kStop};

std::string Where(const OperatorPrompt& prompt) {
  std::string where = prompt.task;
  if (!prompt.cell.empty()) where += " on " + prompt.cell;
  return where + ", " + prompt.episode;
}

std::string Trimmed(const std::string& text) {
  const auto first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const auto last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

}  // namespace

std::string_view ToString(FaultPolicy policy) {
  switch (policy) {
    case FaultPolicy::kAsk: return "ask";
    case FaultPolicy::kRetry: return "retry";
    case FaultPolicy::kStop: return "stop";
  }
  return "unknown";
}

FaultPolicy FaultPolicyFromString(std::string_view text) {
  for (const FaultPolicy policy : kPolicies) {
    if (ToString(policy) == text) return policy;
  }
  throw InvalidArgument("unknown fault policy '" + std::string(text) +
                        "' (known: ask, retry, stop)");
}

bool TerminalOperatorOptions::IsValid(std::string* error) const {
  if (max_retries < 1) {
    if (error != nullptr) *error = "max_retries must be >= 1, got " + std::to_string(max_retries);
    return false;
  }
  return true;
}

TerminalOperator::TerminalOperator(std::istream& in, std::ostream& out,
                                   TerminalOperatorOptions options)
    : in_(in), out_(out), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw InvalidArgument("TerminalOperator: " + why);
}

OperatorDecision TerminalOperator::Ask(const std::string& question) {
  for (;;) {
    out_ << question << " [Enter = go on, q = stop the run (resumable)]: " << std::flush;
    std::string answer;
    if (!std::getline(in_, answer)) {
      out_ << "\nno answer (end of input): stopping the run; it can be resumed\n" << std::flush;
      return OperatorDecision::kStopRun;
    }
    answer = Trimmed(answer);
    if (answer.empty()) return OperatorDecision::kContinue;
    if (answer == "q" || answer == "quit" || answer == "stop") return OperatorDecision::kStopRun;
    out_ << "'" << answer << "' is neither Enter nor q\n";
  }
}

OperatorDecision TerminalOperator::DoResetScene(const OperatorPrompt& prompt) {
  return Ask("Reset the scene of " + Where(prompt) + " and press Enter");
}

OperatorDecision TerminalOperator::DoEpisodeAborted(const OperatorPrompt& prompt) {
  const std::string what = Where(prompt) + " was aborted: " + prompt.message;
  switch (options_.on_fault) {
    case FaultPolicy::kAsk:
      return Ask(what + "\nFix the cell, then press Enter to run the episode again");
    case FaultPolicy::kStop:
      out_ << what << "; stopping the run (--on-fault stop); it can be resumed\n" << std::flush;
      return OperatorDecision::kStopRun;
    case FaultPolicy::kRetry: {
      const int retries = ++retries_[prompt.cell + "\n" + prompt.episode];
      if (retries > options_.max_retries) {
        out_ << what << "; aborted " << retries << " times in a row, stopping the run (it can "
             << "be resumed)\n" << std::flush;
        return OperatorDecision::kStopRun;
      }
      out_ << what << "; running it again (retry " << retries << " of " << options_.max_retries
           << ")\n" << std::flush;
      return OperatorDecision::kContinue;
    }
  }
  return OperatorDecision::kStopRun;
}

}  // namespace boptgmm
