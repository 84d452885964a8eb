#include "boptgmm/infrastructure/progress.h"

#include <sys/ioctl.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

constexpr std::string_view kClearLine = "\r\x1b[K";
constexpr std::string_view kFieldSeparator = "  ";

// Control characters (newlines, escapes) would break the line layout.
std::string Sanitised(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    const auto byte = static_cast<unsigned char>(c);
    if (byte < 0x20 || byte == 0x7f) c = ' ';
  }
  return out;
}

// Columns taken by UTF-8 text, counting each code point as one column.
int Columns(std::string_view text) {
  int columns = 0;
  for (char c : text) {
    if ((static_cast<unsigned char>(c) & 0xC0) != 0x80) ++columns;
  }
  return columns;
}

// The longest prefix of `text` that takes at most `columns` columns, never
// splitting a code point.
std::string_view Prefix(std::string_view text, int columns) {
  int used = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0) == 0x80) continue;
    if (used == columns) return text.substr(0, i);
    ++used;
  }
  return text;
}

// "84%" with `decimals` digits, or "--" for an unknown (NaN) rate. printf
// rounds the exact binary value to nearest-even, the same on every platform.
std::string Percent(double rate, int decimals, std::string_view unit) {
  if (!std::isfinite(rate)) return "--";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, 100.0 * rate);
  return std::string(buffer) + std::string(unit);
}

// "1:20" below an hour, "1:02:03" above; "--" for unknown or absurd values.
std::string Duration(double seconds) {
  if (!(seconds >= 0.0) || seconds >= 1e7) return "--";
  const long long total = std::llround(seconds);
  const long long hours = total / 3600;
  const long long minutes = (total / 60) % 60;
  const long long secs = total % 60;
  char buffer[48];
  if (hours > 0) {
    std::snprintf(buffer, sizeof(buffer), "%lld:%02lld:%02lld", hours, minutes, secs);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%lld:%02lld", minutes, secs);
  }
  return buffer;
}

bool AlwaysDrawn(RunEvent event) { return event != RunEvent::kEpisode; }

std::string DefaultMessage(RunEvent event) {
  switch (event) {
    case RunEvent::kStarted: return "started";
    case RunEvent::kEpisode: return "episode";
    case RunEvent::kEpisodeAborted: return "aborted";
    case RunEvent::kTrial: return "trial";
    case RunEvent::kEvaluation: return "evaluation";
    case RunEvent::kStopped: return "stopped";
  }
  return "event";
}

std::string Message(const RunProgress& progress) {
  return progress.message.empty() ? DefaultMessage(progress.event) : Sanitised(progress.message);
}

}  // namespace

ConsoleProgress::ConsoleProgress(std::ostream& out, ConsoleProgressOptions options)
    : out_(out), options_(options) {
  if (options_.width < 10) {
    throw InvalidArgument("ConsoleProgress width must be >= 10 columns, got " +
                          std::to_string(options_.width));
  }
  if (!(options_.redraw_interval.count() >= 0.0)) {
    throw InvalidArgument("ConsoleProgress redraw interval must be >= 0 s, got " +
                          std::to_string(options_.redraw_interval.count()));
  }
}

ConsoleProgress::~ConsoleProgress() {
  try {
    if (line_open_) out_ << '\n' << std::flush;
  } catch (...) {
    // A destructor must not throw; the terminal is merely left untidy.
  }
}

void ConsoleProgress::DoReport(const RunProgress& progress) noexcept {
  try {
    if (!seen_first_) {
      seen_first_ = true;
      first_training_episodes_ = progress.training_episodes;
      first_elapsed_ = progress.elapsed.count();
    }
    if (options_.interactive) {
      ReportInteractive(progress);
    } else {
      ReportPlain(progress);
    }
  } catch (...) {
    // Swallowed on purpose: see ProgressSink.
  }
}

void ConsoleProgress::ReportPlain(const RunProgress& progress) {
  if (progress.event == RunEvent::kEpisode) return;
  std::string line = "[run " + Sanitised(progress.run) + "] " + Message(progress);
  line += " | episodes " + std::to_string(progress.training_episodes) + "/" +
          std::to_string(progress.training_budget);
  const std::string incumbent = Percent(progress.incumbent_success, 1, " %");
  line += " | incumbent " + incumbent + "\n";
  out_ << line << std::flush;
}

void ConsoleProgress::ReportInteractive(const RunProgress& progress) {
  const double elapsed = progress.elapsed.count();
  const bool due = !drawn_ || AlwaysDrawn(progress.event) || elapsed < last_draw_ ||
                   elapsed - last_draw_ >= options_.redraw_interval.count();
  if (!due) return;
  std::string text;
  if (AlwaysDrawn(progress.event)) {
    text += kClearLine;
    text += "[" + Sanitised(progress.run) + "] " + Message(progress) + "\n";
  }
  text += kClearLine;
  text += LiveLine(progress);
  line_open_ = true;
  if (progress.event == RunEvent::kStopped) {
    text += "\n";
    line_open_ = false;
  }
  drawn_ = true;
  last_draw_ = elapsed;
  out_ << text << std::flush;
}

std::string ConsoleProgress::LiveLine(const RunProgress& p) const {
  std::vector<std::string> fields;
  std::string phase = "[" + Sanitised(p.run) + "] " + ToString(p.phase);
  if (p.evaluation_size > 0) {
    phase += " " + std::to_string(p.evaluation_episodes) + "/" + std::to_string(p.evaluation_size);
  }
  fields.push_back(std::move(phase));

  std::string episodes =
      "ep " + std::to_string(p.training_episodes) + "/" + std::to_string(p.training_budget);
  if (p.training_budget > 0) {
    episodes += " " + Percent(static_cast<double>(p.training_episodes) / p.training_budget, 0, "%");
  }
  fields.push_back(std::move(episodes));

  // ETA from this process's own training rate.
  const int done_here = p.training_episodes - first_training_episodes_;
  const double time_here = p.elapsed.count() - first_elapsed_;
  const int remaining = p.training_budget > p.training_episodes
                            ? p.training_budget - p.training_episodes
                            : 0;
  std::string eta = "--";
  if (remaining == 0 && p.training_budget > 0) {
    eta = Duration(0.0);
  } else if (done_here > 0 && time_here > 0.0) {
    eta = Duration(remaining * time_here / done_here);
  }
  fields.push_back(Duration(p.elapsed.count()) + " ETA " + eta);

  fields.push_back("incumbent " + Percent(p.incumbent_success, 0, "%"));
  fields.push_back("base " + Percent(p.base_success, 0, "%"));
  std::string trials = "trials " + std::to_string(p.trials);
  if (p.trials > 0) trials += " last " + Percent(p.trial_success, 0, "%");
  fields.push_back(std::move(trials));

  // Whole fields while they fit; the first one is cut if it alone is too wide.
  const int limit = options_.width - 1;
  std::string line(Prefix(fields.front(), limit));
  int used = Columns(line);
  for (std::size_t i = 1; i < fields.size(); ++i) {
    const int need = static_cast<int>(kFieldSeparator.size()) + Columns(fields[i]);
    if (used + need > limit) break;
    line += kFieldSeparator;
    line += fields[i];
    used += need;
  }
  return line;
}

int TerminalWidth(int fd, int fallback) {
  winsize size{};
  if (ioctl(fd, TIOCGWINSZ, &size) == 0 && size.ws_col > 0) return size.ws_col;
  return fallback;
}

}  // namespace boptgmm
