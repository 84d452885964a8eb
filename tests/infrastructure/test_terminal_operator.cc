// The terminal operator: what a person's answers mean, and the retry and
// stop policies for aborted episodes.

#include <sstream>
#include <string>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/terminal_operator.h"

namespace boptgmm {
namespace {

OperatorPrompt Prompt(const std::string& episode = "training trial 3, episode 1") {
  return {.cell = "robot cell1", .task = "drawer", .episode = episode,
          .message = "robot lost: no state for 0.15 s"};
}

std::size_t Count(const std::string& text, const std::string& part) {
  std::size_t count = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++count;
  return count;
}

TEST_CASE("TerminalOperator: Enter goes on, q stops, end of input stops, other text asks again",
          "[infrastructure][operator]") {
  std::istringstream in("\n  q \nmaybe\n\nstop\n");
  std::ostringstream out;
  TerminalOperator person(in, out, {.on_fault = FaultPolicy::kAsk});
  CHECK(person.ResetScene(Prompt()) == OperatorDecision::kContinue);
  CHECK(person.ResetScene(Prompt()) == OperatorDecision::kStopRun);
  // "maybe" is refused, then Enter.
  CHECK(person.EpisodeAborted(Prompt()) == OperatorDecision::kContinue);
  CHECK(person.EpisodeAborted(Prompt()) == OperatorDecision::kStopRun);
  CHECK(person.ResetScene(Prompt()) == OperatorDecision::kStopRun);  // end of input
  const std::string said = out.str();
  CHECK(Count(said, "Reset the scene of drawer on robot cell1, training trial 3, episode 1") == 3);
  CHECK(said.find("'maybe' is neither Enter nor q") != std::string::npos);
  CHECK(said.find("was aborted: robot lost: no state for 0.15 s") != std::string::npos);
  CHECK(said.find("end of input") != std::string::npos);
}

TEST_CASE("TerminalOperator under --on-fault retry retries each episode a bounded number of times",
          "[infrastructure][operator]") {
  std::istringstream in;  // never read
  std::ostringstream out;
  TerminalOperator person(in, out, {.on_fault = FaultPolicy::kRetry, .max_retries = 2});
  CHECK(person.EpisodeAborted(Prompt("a")) == OperatorDecision::kContinue);
  CHECK(person.EpisodeAborted(Prompt("a")) == OperatorDecision::kContinue);
  CHECK(person.EpisodeAborted(Prompt("b")) == OperatorDecision::kContinue);  // its own count
  CHECK(person.EpisodeAborted(Prompt("a")) == OperatorDecision::kStopRun);
  CHECK(out.str().find("retry 2 of 2") != std::string::npos);
  CHECK(out.str().find("aborted 3 times in a row") != std::string::npos);
}

TEST_CASE("TerminalOperator under --on-fault stop stops at the first abort",
          "[infrastructure][operator]") {
  std::istringstream in("\n");
  std::ostringstream out;
  TerminalOperator person(in, out, {.on_fault = FaultPolicy::kStop});
  CHECK(person.EpisodeAborted(Prompt()) == OperatorDecision::kStopRun);
  CHECK(out.str().find("--on-fault stop") != std::string::npos);
  // A scene reset still needs the person.
  CHECK(person.ResetScene(Prompt()) == OperatorDecision::kContinue);
}

TEST_CASE("FaultPolicy names round-trip and bad options are refused", "[infrastructure][operator]") {
  for (const FaultPolicy policy : {FaultPolicy::kAsk, FaultPolicy::kRetry, FaultPolicy::kStop}) {
    CHECK(FaultPolicyFromString(ToString(policy)) == policy);
  }
  CHECK_THROWS_WITH(FaultPolicyFromString("later"),
                    Catch::Contains("'later'") && Catch::Contains("ask, retry, stop"));
  std::istringstream in;
  std::ostringstream out;
  CHECK_THROWS_AS(TerminalOperator(in, out, {.on_fault = FaultPolicy::kRetry, .max_retries = 0}),
                  InvalidArgument);
}

}  // namespace
}  // namespace boptgmm
