// SignalStopRequest: raising SIGINT/SIGTERM in-process requests a stop, the
// previous handlers come back on destruction, a second Ctrl-C kills.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/signals.h"

namespace boptgmm {
namespace {

volatile sig_atomic_t test_handler_calls = 0;
extern "C" void CountingHandler(int) { test_handler_calls = test_handler_calls + 1; }

// Installs CountingHandler for `number` for the scope of the test.
class ScopedTestHandler {
 public:
  explicit ScopedTestHandler(int number) : number_(number) {
    struct sigaction action {};
    action.sa_handler = CountingHandler;
    sigemptyset(&action.sa_mask);
    REQUIRE(sigaction(number_, &action, &previous_) == 0);
  }
  ~ScopedTestHandler() { sigaction(number_, &previous_, nullptr); }
  ScopedTestHandler(const ScopedTestHandler&) = delete;
  ScopedTestHandler& operator=(const ScopedTestHandler&) = delete;

 private:
  int number_;
  struct sigaction previous_ {};
};

void (*CurrentHandler(int number))(int) {
  struct sigaction current {};
  sigaction(number, nullptr, &current);
  return current.sa_handler;
}

TEST_CASE("SIGINT requests a stop and the previous handler returns afterwards",
          "[infrastructure][signals]") {
  ScopedTestHandler interrupt(SIGINT);
  ScopedTestHandler terminate(SIGTERM);
  test_handler_calls = 0;
  {
    SignalStopRequest stop;
    CHECK_FALSE(stop.requested());
    CHECK(stop.signal() == 0);
    CHECK(CurrentHandler(SIGINT) != &CountingHandler);
    REQUIRE(raise(SIGINT) == 0);
    CHECK(stop.requested());
    CHECK(stop.signal() == SIGINT);
    // A SIGTERM after the SIGINT is absorbed and does not change the cause.
    REQUIRE(raise(SIGTERM) == 0);
    CHECK(stop.signal() == SIGINT);
    CHECK(test_handler_calls == 0);
  }
  CHECK(CurrentHandler(SIGINT) == &CountingHandler);
  CHECK(CurrentHandler(SIGTERM) == &CountingHandler);
  REQUIRE(raise(SIGINT) == 0);
  CHECK(test_handler_calls == 1);
}

TEST_CASE("SIGTERM requests a stop and a new instance starts unrequested",
          "[infrastructure][signals]") {
  ScopedTestHandler interrupt(SIGINT);
  ScopedTestHandler terminate(SIGTERM);
  {
    SignalStopRequest stop;
    REQUIRE(raise(SIGTERM) == 0);
    CHECK(stop.requested());
    CHECK(stop.signal() == SIGTERM);
    // Seen through the port, as a use-case sees it.
    const StopRequest& port = stop;
    CHECK(port.requested());
  }
  SignalStopRequest again;
  CHECK_FALSE(again.requested());
  CHECK(again.signal() == 0);
}

TEST_CASE("Only one SignalStopRequest may exist at a time", "[infrastructure][signals]") {
  ScopedTestHandler interrupt(SIGINT);
  SignalStopRequest first;
  CHECK_THROWS_AS(SignalStopRequest(), InvalidArgument);
  // The failed construction must leave the first one's handlers in place.
  REQUIRE(raise(SIGINT) == 0);
  CHECK(first.signal() == SIGINT);
}

TEST_CASE("A second SIGINT while a stop is pending kills the process",
          "[infrastructure][signals]") {
  // In a child process, since the point is that it dies.
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    SignalStopRequest stop;
    raise(SIGINT);
    if (!stop.requested()) _exit(3);
    raise(SIGINT);
    _exit(4);  // Not reached when the second SIGINT kills.
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE(WIFSIGNALED(status));
  CHECK(WTERMSIG(status) == SIGINT);
}

TEST_CASE("A second SIGTERM while a stop is pending does not kill",
          "[infrastructure][signals]") {
  const pid_t child = fork();
  REQUIRE(child >= 0);
  if (child == 0) {
    SignalStopRequest stop;
    raise(SIGTERM);
    raise(SIGTERM);
    _exit(stop.signal() == SIGTERM ? 7 : 8);
  }
  int status = 0;
  REQUIRE(waitpid(child, &status, 0) == child);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 7);
}

}  // namespace
}  // namespace boptgmm
