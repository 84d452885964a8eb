#pragma once
/// @file
/// A small thread-safe logger writing plain timestamped lines to a stream.

#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>

namespace boptgmm {

/// Severity of a log line, in increasing order.
enum class LogLevel { kDebug, kInfo, kWarning, kError, kOff };

/// "debug", "info", "warning", "error", "off".
std::string_view ToString(LogLevel level);

/// The level named by `name` (as ToString writes it; "warn" also accepted), or
/// nullopt when it names none.
std::optional<LogLevel> ParseLogLevel(std::string_view name);

/// Writes lines "2024-05-01T12:00:00.123Z WARNING message" to a stream. Lines
/// below the threshold are dropped. Each call writes one whole line (newlines
/// inside a message become spaces) under a mutex, so lines from several
/// threads never interleave. Not copyable or movable; the stream must outlive
/// the logger.
class Logger {
 public:
  /// Where the timestamps come from; tests pass a fixed clock.
  using Clock = std::function<std::chrono::system_clock::time_point()>;

  /// @param clock defaults to std::chrono::system_clock::now.
  explicit Logger(std::ostream& out, LogLevel threshold = LogLevel::kInfo, Clock clock = {});
  Logger(const Logger&) = delete;
  Logger& operator=(const Logger&) = delete;
  Logger(Logger&&) = delete;
  Logger& operator=(Logger&&) = delete;

  void set_threshold(LogLevel threshold) { threshold_.store(threshold); }
  LogLevel threshold() const { return threshold_.load(); }
  /// Whether a line at `level` would be written (kOff never is).
  bool Enabled(LogLevel level) const {
    return level != LogLevel::kOff && level >= threshold_.load();
  }

  /// Writes `message` at `level` if enabled.
  void Log(LogLevel level, std::string_view message);
  void Debug(std::string_view message) { Log(LogLevel::kDebug, message); }
  void Info(std::string_view message) { Log(LogLevel::kInfo, message); }
  void Warning(std::string_view message) { Log(LogLevel::kWarning, message); }
  void Error(std::string_view message) { Log(LogLevel::kError, message); }

 private:
  std::ostream& out_;
  std::atomic<LogLevel> threshold_;
  Clock clock_;
  std::mutex mutex_;
};

/// ISO 8601 UTC with milliseconds, e.g. "2024-05-01T12:00:00.123Z".
std::string FormatUtcMilliseconds(std::chrono::system_clock::time_point time);

}  // namespace boptgmm
