#include "boptgmm/infrastructure/log.h"

#include <cstdio>
#include <ctime>
#include <utility>

namespace boptgmm {

std::string_view ToString(LogLevel level) {
  switch (level) {
    case LogLevel::kDebug: return "debug";
    case LogLevel::kInfo: return "info";
    case LogLevel::kWarning: return "warning";
    case LogLevel::kError: return "error";
    case LogLevel::kOff: return "off";
  }
  return "off";
}

std::optional<LogLevel> ParseLogLevel(std::string_view name) {
  for (LogLevel level : {LogLevel::kDebug, LogLevel::kInfo, LogLevel::kWarning,
                         LogLevel::kError, LogLevel::kOff}) {
    if (name == ToString(level)) return level;
  }
  if (name == "warn") return LogLevel::kWarning;
  return std::nullopt;
}

std::string FormatUtcMilliseconds(std::chrono::system_clock::time_point time) {
  using namespace std::chrono;
  const auto since_epoch = duration_cast<milliseconds>(time.time_since_epoch());
  // Floor, so times before 1970 still get milliseconds in [0, 999].
  auto seconds_part = duration_cast<seconds>(since_epoch);
  if (seconds_part > since_epoch) seconds_part -= seconds(1);
  const long long millis = (since_epoch - seconds_part).count();
  const std::time_t t = static_cast<std::time_t>(seconds_part.count());
  std::tm utc{};
  gmtime_r(&t, &utc);
  char buffer[40];
  const std::size_t n = std::strftime(buffer, sizeof(buffer), "%Y-%m-%dT%H:%M:%S", &utc);
  char millis_text[24];
  std::snprintf(millis_text, sizeof(millis_text), ".%03lldZ", millis);
  return std::string(buffer, n) + millis_text;
}

Logger::Logger(std::ostream& out, LogLevel threshold, Clock clock)
    : out_(out), threshold_(threshold), clock_(std::move(clock)) {
  if (!clock_) clock_ = [] { return std::chrono::system_clock::now(); };
}

void Logger::Log(LogLevel level, std::string_view message) {
  if (!Enabled(level)) return;
  // Build the whole line first so the lock covers only the write.
  std::string line = FormatUtcMilliseconds(clock_());
  line += ' ';
  std::string name(ToString(level));
  for (char& c : name) c = static_cast<char>(c - 'a' + 'A');
  line += name;
  line += ' ';
  for (char c : message) line += (c == '\n' || c == '\r') ? ' ' : c;
  line += '\n';
  const std::lock_guard<std::mutex> lock(mutex_);
  out_ << line << std::flush;
}

}  // namespace boptgmm
