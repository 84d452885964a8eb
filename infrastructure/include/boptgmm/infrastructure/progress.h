#pragma once
/// @file
/// Progress of a run on the console: a live line on a terminal, plain log
/// lines otherwise.

#include <chrono>
#include <ostream>
#include <string>

#include "boptgmm/application/ports/run_events.h"

namespace boptgmm {

/// How a ConsoleProgress draws.
struct ConsoleProgressOptions {
  /// true: one live line rewritten in place ("\r", "\x1b[K"), for a terminal
  /// (the composition passes isatty(STDERR_FILENO)). false: plain lines, no
  /// control characters, for logs and pipes.
  bool interactive = false;
  /// Columns of the terminal, >= 10. The live line uses at most width - 1 of
  /// them, so the cursor never sits in the last column (where a terminal may
  /// wrap). Ignored when not interactive.
  int width = 100;
  /// Minimum time between two redraws caused by episode events, measured on
  /// the events' own `elapsed` field (so tests need no real clock), >= 0.
  std::chrono::duration<double> redraw_interval{0.1};
};

/// A ProgressSink writing to a stream (normally std::cerr).
///
/// Interactive, the live line reads, fields separated by two spaces:
///   [drawer-1] training  ep 96/500 19%  0:19 ETA 1:20  incumbent 84%  base 62%  trials 12 last 88%
/// (run and phase, with "12/50" after the phase during a deep evaluation;
/// training episodes and their share of the budget; this process's elapsed
/// time and the estimated time left; deep-evaluated incumbent and base
/// success; trials stored and the last completed trial's success). Rates are
/// whole percent here; an unknown one (NaN) shows as "--". Fields that do not
/// fit the width are dropped from the end, whole, so the most useful ones
/// survive a narrow terminal. The ETA is the remaining training episodes at
/// the rate of this process (training episodes since its first event over
/// the elapsed time since then, deep evaluations included), "--" before the
/// first training episode. Messages of started, trial, evaluation and
/// stopped events are printed as permanent lines above the live line; the
/// stopped event leaves the final live line on screen and ends it.
///
/// Not interactive, only started, trial, evaluation and stopped events write,
/// one line each, without timestamps:
///   [run drawer-1] trial 12: 7/8 successes | episodes 96/500 | incumbent 84.0 %
///
/// Never throws from Report (a display problem must not stop a run). Text is
/// sanitised: control characters in run names and messages become spaces.
/// Not copyable or movable; the stream must outlive the sink.
class ConsoleProgress final : public ProgressSink {
 public:
  /// @throws InvalidArgument if options.width < 10 or the redraw interval is
  ///         negative or NaN.
  explicit ConsoleProgress(std::ostream& out, ConsoleProgressOptions options = {});
  /// Ends an open live line with a newline, so later output starts clean.
  ~ConsoleProgress() override;

 private:
  void DoReport(const RunProgress& progress) noexcept override;
  void ReportInteractive(const RunProgress& progress);
  void ReportPlain(const RunProgress& progress);
  std::string LiveLine(const RunProgress& progress) const;

  std::ostream& out_;
  ConsoleProgressOptions options_;
  // The first event fixes the origin of this process's training rate.
  bool seen_first_ = false;
  int first_training_episodes_ = 0;
  double first_elapsed_ = 0.0;
  // Throttling state, in the events' elapsed seconds.
  bool drawn_ = false;
  double last_draw_ = 0.0;
  bool line_open_ = false;
};

/// Columns of the terminal on file descriptor `fd`, or `fallback` when `fd`
/// is not a terminal or reports no size.
int TerminalWidth(int fd, int fallback = 100);

}  // namespace boptgmm
