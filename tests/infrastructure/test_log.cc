// The logger: format, threshold, one whole line per call across threads.

#include <chrono>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "boptgmm/infrastructure/log.h"

namespace boptgmm {
namespace {

std::chrono::system_clock::time_point FixedTime() {
  // 2024-05-01T12:34:56.789Z
  return std::chrono::system_clock::time_point(std::chrono::milliseconds(1714566896789));
}

TEST_CASE("Logger writes timestamped plain lines at or above its threshold",
          "[infrastructure][log]") {
  std::ostringstream out;
  Logger log(out, LogLevel::kInfo, FixedTime);
  log.Debug("hidden");
  log.Info("fitting 5 components");
  log.Warning("did not converge\nafter 100 iterations");
  log.Error("gone");
  log.Log(LogLevel::kOff, "never");
  CHECK(out.str() ==
        "2024-05-01T12:34:56.789Z INFO fitting 5 components\n"
        "2024-05-01T12:34:56.789Z WARNING did not converge after 100 iterations\n"
        "2024-05-01T12:34:56.789Z ERROR gone\n");

  log.set_threshold(LogLevel::kOff);
  log.Error("silenced");
  CHECK(out.str().find("silenced") == std::string::npos);
  CHECK_FALSE(log.Enabled(LogLevel::kError));
  log.set_threshold(LogLevel::kDebug);
  CHECK(log.Enabled(LogLevel::kDebug));
}

TEST_CASE("Log levels parse from their names", "[infrastructure][log]") {
  CHECK(ParseLogLevel("debug") == LogLevel::kDebug);
  CHECK(ParseLogLevel("info") == LogLevel::kInfo);
  CHECK(ParseLogLevel("warning") == LogLevel::kWarning);
  CHECK(ParseLogLevel("warn") == LogLevel::kWarning);
  CHECK(ParseLogLevel("error") == LogLevel::kError);
  CHECK(ParseLogLevel("off") == LogLevel::kOff);
  CHECK_FALSE(ParseLogLevel("INFO").has_value());
  CHECK(ToString(LogLevel::kWarning) == "warning");
}

TEST_CASE("UTC timestamps have milliseconds, also before 1970", "[infrastructure][log]") {
  using std::chrono::milliseconds;
  using std::chrono::system_clock;
  CHECK(FormatUtcMilliseconds(system_clock::time_point(milliseconds(0))) ==
        "1970-01-01T00:00:00.000Z");
  CHECK(FormatUtcMilliseconds(system_clock::time_point(milliseconds(-1))) ==
        "1969-12-31T23:59:59.999Z");
  CHECK(FormatUtcMilliseconds(FixedTime()) == "2024-05-01T12:34:56.789Z");
}

TEST_CASE("Logger lines from many threads never interleave", "[infrastructure][log]") {
  std::ostringstream out;
  Logger log(out, LogLevel::kInfo, FixedTime);
  constexpr int kThreads = 4;
  constexpr int kLines = 500;
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t) {
    threads.emplace_back([&log, t] {
      const std::string message = "thread " + std::to_string(t) + " " + std::string(40, 'a' + t);
      for (int i = 0; i < kLines; ++i) log.Info(message);
    });
  }
  for (std::thread& thread : threads) thread.join();
  std::istringstream in(out.str());
  std::string line;
  int count = 0;
  while (std::getline(in, line)) {
    ++count;
    // Every line is exactly one of the four messages.
    const char c = line.back();
    REQUIRE(c >= 'a');
    REQUIRE(c < 'a' + kThreads);
    const int t = c - 'a';
    CHECK(line == "2024-05-01T12:34:56.789Z INFO thread " + std::to_string(t) + " " +
                      std::string(40, c));
  }
  CHECK(count == kThreads * kLines);
}

}  // namespace
}  // namespace boptgmm
