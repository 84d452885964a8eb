// ConsoleProgress: exact output of both modes, throttling, ETA, width.

#include <chrono>
#include <limits>
#include <sstream>
#include <streambuf>
#include <string>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/progress.h"

namespace boptgmm {
namespace {

constexpr double kUnknown = std::numeric_limits<double>::quiet_NaN();
const std::string kClear = "\r\x1b[K";

// A drawer run 100 of 500 training episodes in, as most tests see it.
RunProgress Training(RunEvent event, int episodes, double elapsed_seconds,
                     std::string message = "") {
  return RunProgress{.event = event,
                     .phase = RunPhase::kTraining,
                     .run = "drawer-1",
                     .training_episodes = episodes,
                     .training_budget = 500,
                     .trials = 12,
                     .trial_success = 0.875,
                     .base_success = 0.62,
                     .incumbent_success = 0.84,
                     .elapsed = std::chrono::duration<double>(elapsed_seconds),
                     .message = std::move(message)};
}

RunProgress Started(int episodes = 0) {
  RunProgress started = Training(RunEvent::kStarted, episodes, 0.0, "started");
  started.trials = 0;
  started.trial_success = kUnknown;
  started.base_success = kUnknown;
  started.incumbent_success = kUnknown;
  return started;
}

TEST_CASE("Plain progress writes one line per started, trial, evaluation and stop",
          "[infrastructure][progress]") {
  std::ostringstream out;
  ConsoleProgress progress(out, {.interactive = false});
  RunProgress started = Started();
  started.message = "started with seed 7";
  progress.Report(started);
  progress.Report(Training(RunEvent::kEpisode, 1, 0.5, "episode 1"));
  RunProgress base = started;
  base.event = RunEvent::kEvaluation;
  base.base_success = 0.62;
  base.message = "base policy: 31/50 successes";
  progress.Report(base);
  progress.Report(Training(RunEvent::kTrial, 96, 20.0, "trial 12: 7/8 successes, cost 0.125"));
  progress.Report(Training(RunEvent::kEvaluation, 96, 25.0, "incumbent: 42/50 successes"));
  progress.Report(Training(RunEvent::kStopped, 96, 26.0, "interrupted\nby SIGINT"));
  progress.Report(Training(RunEvent::kStopped, 96, 26.0));
  CHECK(out.str() ==
        "[run drawer-1] started with seed 7 | episodes 0/500 | incumbent --\n"
        "[run drawer-1] base policy: 31/50 successes | episodes 0/500 | incumbent --\n"
        "[run drawer-1] trial 12: 7/8 successes, cost 0.125 | episodes 96/500 | incumbent 84.0 %\n"
        "[run drawer-1] incumbent: 42/50 successes | episodes 96/500 | incumbent 84.0 %\n"
        "[run drawer-1] interrupted by SIGINT | episodes 96/500 | incumbent 84.0 %\n"
        "[run drawer-1] stopped | episodes 96/500 | incumbent 84.0 %\n");
}

TEST_CASE("The live line shows phase, episodes, ETA and success rates",
          "[infrastructure][progress]") {
  std::ostringstream out;
  {
    ConsoleProgress progress(out, {.interactive = true});
    progress.Report(Started());
    // 100 of 500 episodes in 20 s: 400 left at 5 per second.
    progress.Report(Training(RunEvent::kEpisode, 100, 20.0));
  }
  CHECK(out.str() ==
        kClear + "[drawer-1] started\n" + kClear +
        "[drawer-1] training  ep 0/500 0%  0:00 ETA --  incumbent --  base --  trials 0" +
        kClear +
        "[drawer-1] training  ep 100/500 20%  0:20 ETA 1:20  incumbent 84%  base 62%  trials 12 "
        "last 88%"
        // The destructor ends the open live line.
        "\n");
}

TEST_CASE("Trial and evaluation messages go above the live line; stop ends it",
          "[infrastructure][progress]") {
  std::ostringstream out;
  ConsoleProgress progress(out, {.interactive = true, .width = 60});
  progress.Report(Training(RunEvent::kTrial, 96, 19.0, "trial 12: 7/8 successes"));
  RunProgress evaluation = Training(RunEvent::kEpisode, 96, 21.0);
  evaluation.phase = RunPhase::kIncumbentEvaluation;
  evaluation.evaluation_episodes = 12;
  evaluation.evaluation_size = 50;
  progress.Report(evaluation);
  progress.Report(Training(RunEvent::kStopped, 96, 30.0, "interrupted"));
  // Only the first event is seen, so the rate (and the ETA) is unknown.
  CHECK(out.str() == kClear + "[drawer-1] trial 12: 7/8 successes\n" + kClear +
                         "[drawer-1] training  ep 96/500 19%  0:19 ETA --" + kClear +
                         "[drawer-1] incumbent evaluation 12/50  ep 96/500 19%" + kClear +
                         "[drawer-1] interrupted\n" + kClear +
                         "[drawer-1] training  ep 96/500 19%  0:30 ETA --\n");
}

TEST_CASE("Episode events redraw at most every 100 ms of event time",
          "[infrastructure][progress]") {
  std::ostringstream out;
  ConsoleProgress progress(out, {.interactive = true, .width = 40});
  progress.Report(Training(RunEvent::kEpisode, 1, 0.0));    // first: drawn
  progress.Report(Training(RunEvent::kEpisode, 2, 0.05));   // too soon
  progress.Report(Training(RunEvent::kEpisode, 3, 0.10));   // drawn
  progress.Report(Training(RunEvent::kEpisode, 4, 0.15));   // too soon
  progress.Report(Training(RunEvent::kTrial, 4, 0.16, "trial 1"));  // always drawn
  progress.Report(Training(RunEvent::kEpisode, 5, 0.20));   // too soon after the trial
  progress.Report(Training(RunEvent::kEpisode, 6, 0.27));   // drawn
  CHECK(out.str() == kClear + "[drawer-1] training  ep 1/500 0%" +  //
                         kClear + "[drawer-1] training  ep 3/500 1%" +  //
                         kClear + "[drawer-1] trial 1\n" +              //
                         kClear + "[drawer-1] training  ep 4/500 1%" +  //
                         kClear + "[drawer-1] training  ep 6/500 1%");
}

TEST_CASE("The ETA uses this process's rate and formats hours", "[infrastructure][progress]") {
  const auto live_time = [](int first, int episodes, double elapsed, int budget) {
    std::ostringstream out;
    ConsoleProgress progress(out, {.interactive = true, .width = 200});
    RunProgress start = Started(first);
    start.training_budget = budget;
    progress.Report(start);
    RunProgress now = Training(RunEvent::kEpisode, episodes, elapsed);
    now.training_budget = budget;
    out.str("");
    progress.Report(now);
    const std::string text = out.str();
    // The third field: "<elapsed> ETA <left>".
    const std::size_t begin = text.find("%  ") + 3;
    return text.substr(begin, text.find("  ", begin) - begin);
  };
  CHECK(live_time(0, 100, 20.0, 500) == "0:20 ETA 1:20");
  // Resumed at 200: 50 episodes in 100 s here, 250 left.
  CHECK(live_time(200, 250, 100.0, 500) == "1:40 ETA 8:20");
  // 4000 left at one per second.
  CHECK(live_time(0, 1000, 1000.0, 5000) == "16:40 ETA 1:06:40");
  CHECK(live_time(0, 500, 61.4, 500) == "1:01 ETA 0:00");
  CHECK(live_time(300, 300, 5.0, 500) == "0:05 ETA --");
}

TEST_CASE("The live line drops whole fields to fit the width", "[infrastructure][progress]") {
  const auto line_at = [](int width) {
    std::ostringstream out;
    ConsoleProgress progress(out, {.interactive = true, .width = width});
    progress.Report(Training(RunEvent::kEpisode, 100, 20.0));
    return out.str().substr(kClear.size());
  };
  // Elapsed 20.0 s shows as 0:20 and the rate is unknown from a single event.
  const std::string expected_full =
      "[drawer-1] training  ep 100/500 20%  0:20 ETA --  incumbent 84%  base 62%  trials 12 last "
      "88%";
  CHECK(line_at(100) == expected_full);
  CHECK(line_at(static_cast<int>(expected_full.size()) + 1) == expected_full);
  CHECK(line_at(static_cast<int>(expected_full.size())) ==
        "[drawer-1] training  ep 100/500 20%  0:20 ETA --  incumbent 84%  base 62%");
  CHECK(line_at(60) == "[drawer-1] training  ep 100/500 20%  0:20 ETA --");
  CHECK(line_at(36) == "[drawer-1] training  ep 100/500 20%");
  CHECK(line_at(35) == "[drawer-1] training");
  CHECK(line_at(10) == "[drawer-1");
}

TEST_CASE("Control characters in names and messages cannot break the display",
          "[infrastructure][progress]") {
  std::ostringstream out;
  ConsoleProgress progress(out, {.interactive = false});
  RunProgress trial = Training(RunEvent::kTrial, 8, 1.0, "bad\x1b[2J\rtext");
  trial.run = "a\nb";
  progress.Report(trial);
  CHECK(out.str() == "[run a b] bad [2J text | episodes 8/500 | incumbent 84.0 %\n");
}

// A stream buffer that refuses every write.
class FullDisk final : public std::streambuf {
 protected:
  int_type overflow(int_type) override { return traits_type::eof(); }
  std::streamsize xsputn(const char*, std::streamsize) override { return 0; }
};

TEST_CASE("A failing stream never makes Report throw", "[infrastructure][progress]") {
  FullDisk buffer;
  std::ostream out(&buffer);
  out.exceptions(std::ios::badbit | std::ios::failbit);
  for (const bool interactive : {false, true}) {
    out.clear();
    ConsoleProgress progress(out, {.interactive = interactive});
    progress.Report(Training(RunEvent::kTrial, 8, 1.0, "trial 1"));
    progress.Report(Training(RunEvent::kStopped, 8, 2.0, "done"));
    // The writes were attempted and failed; Report swallowed the exceptions.
    CHECK(out.bad());
  }
}

TEST_CASE("ConsoleProgress rejects unusable options", "[infrastructure][progress]") {
  std::ostringstream out;
  CHECK_THROWS_AS(ConsoleProgress(out, {.interactive = true, .width = 9}), InvalidArgument);
  CHECK_THROWS_AS(ConsoleProgress(out, {.redraw_interval = std::chrono::duration<double>(-1.0)}),
                  InvalidArgument);
  CHECK(TerminalWidth(-1, 77) == 77);
}

}  // namespace
}  // namespace boptgmm
