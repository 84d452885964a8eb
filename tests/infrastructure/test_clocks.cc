// SystemClock: ISO 8601 UTC timestamps and a monotonic clock.

#include <chrono>
#include <regex>
#include <string>

#include <catch2/catch.hpp>

#include "boptgmm/infrastructure/clocks.h"

namespace boptgmm {
namespace {

TEST_CASE("UTC timestamps are ISO 8601 to whole seconds", "[infrastructure][clocks]") {
  using std::chrono::milliseconds;
  using std::chrono::system_clock;
  CHECK(FormatUtcSeconds(system_clock::time_point(milliseconds(0))) == "1970-01-01T00:00:00Z");
  // 2026-12-14T07:00:00.999Z: the fraction is dropped, not rounded up.
  CHECK(FormatUtcSeconds(system_clock::time_point(milliseconds(1797231600999))) ==
        "2026-12-14T07:00:00Z");
  CHECK(FormatUtcSeconds(system_clock::time_point(milliseconds(-1))) ==
        "1969-12-31T23:59:59Z");

  const SystemClock clock;
  const std::string now = clock.UtcTimestamp();
  CHECK(std::regex_match(now, std::regex(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}Z)")));
  CHECK(now >= "2024-01-01T00:00:00Z");
}

TEST_CASE("The monotonic clock starts near zero and never goes back",
          "[infrastructure][clocks]") {
  const SystemClock clock;
  const Clock& port = clock;
  double previous = port.Monotonic().count();
  CHECK(previous >= 0.0);
  CHECK(previous < 60.0);  // measured from construction, not from boot
  for (int i = 0; i < 10000; ++i) {
    const double now = port.Monotonic().count();
    REQUIRE(now >= previous);
    previous = now;
  }
}

}  // namespace
}  // namespace boptgmm
