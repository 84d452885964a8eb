// ThreadPool: the worker-count limit, and a clean failure (every started
// worker stopped and joined, the system's reason in the error) when the
// system refuses a thread.

#include <sys/resource.h>
#include <sys/wait.h>
#include <grp.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <new>
#include <string>
#include <system_error>
#include <thread>
#include <utility>

#include <catch2/catch.hpp>

#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/thread_pool.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;

// Kills the test process with SIGALRM if the scope lasts `seconds`: a pool
// that fails to join its workers hangs in its destructors, and that must
// fail the test rather than stall the suite.
class ScopedAlarm {
 public:
  explicit ScopedAlarm(unsigned seconds) { alarm(seconds); }
  ~ScopedAlarm() { alarm(0); }
  ScopedAlarm(const ScopedAlarm&) = delete;
  ScopedAlarm& operator=(const ScopedAlarm&) = delete;
};

TEST_CASE("ThreadPool accepts 0 to MaxThreadPoolWorkers() workers and refuses the rest",
          "[infrastructure][thread_pool]") {
  const int hardware = static_cast<int>(std::thread::hardware_concurrency());
  const int limit = MaxThreadPoolWorkers();
  CHECK(limit >= 256);
  CHECK(limit >= 4 * hardware);
  CHECK(limit == std::max(256, 4 * std::max(1, hardware)));
  for (int accepted : {0, 1, 2, limit}) CHECK(ThreadPoolWorkersError(accepted).empty());
  for (int refused : {-1, limit + 1, 100000}) {
    const std::string error = ThreadPoolWorkersError(refused);
    CHECK_THAT(error, Contains("must be in [0, " + std::to_string(limit) + "]"));
    CHECK_THAT(error, Contains("got " + std::to_string(refused)));
    CHECK_THROWS_WITH(ThreadPool(refused), Contains("ThreadPool: num_workers " + error));
    CHECK_THROWS_AS(ThreadPool(refused), InvalidArgument);
    CHECK_THROWS_AS(ThreadPoolExecutor(refused), InvalidArgument);
  }
}

// Starts real threads until call `refuse_at` (1-based), which throws what
// std::thread throws when pthread_create fails with EAGAIN. Counts the
// threads whose body has returned.
struct RefusingStarter {
  int refuse_at = 0;
  int calls = 0;
  std::atomic<int> finished{0};

  ThreadStarter Starter() {
    return [this](std::function<void()> body) {
      if (++calls == refuse_at) {
        throw std::system_error(std::make_error_code(std::errc::resource_unavailable_try_again));
      }
      return std::thread([this, body = std::move(body)] {
        body();
        ++finished;
      });
    };
  }
};

TEST_CASE("A refused thread stops and joins the workers started before it",
          "[infrastructure][thread_pool]") {
  const ScopedAlarm bound(60);
  RefusingStarter start{.refuse_at = 4};
  std::string message;
  try {
    ThreadPool pool(8, start.Starter());
    FAIL("the pool started although thread 4 was refused");
  } catch (const ExternalError& e) {
    message = e.what();
  }
  CHECK(start.calls == 4);
  // Joined before the throw, so all three have returned by now.
  CHECK(start.finished.load() == 3);
  CHECK_THAT(message, Contains("refused to start worker thread 4 of the 7 asked for "
                               "(8 workers including the calling thread)"));
  CHECK_THAT(message,
             Contains(std::make_error_code(std::errc::resource_unavailable_try_again).message()));
  CHECK_THAT(message, Contains("the 3 started were stopped"));
  CHECK_THAT(message, Contains("ulimit -u"));

  // Refused at the first thread: nothing to join, same error.
  RefusingStarter first{.refuse_at = 1};
  CHECK_THROWS_WITH(ThreadPool(3, first.Starter()),
                    Contains("worker thread 1 of the 2 asked for") &&
                        Contains("the 0 started were stopped"));
  CHECK(first.finished.load() == 0);
}

TEST_CASE("Any other failure to start a thread also joins the started ones first",
          "[infrastructure][thread_pool]") {
  const ScopedAlarm bound(60);
  int calls = 0;
  std::atomic<int> finished{0};
  const ThreadStarter start = [&](std::function<void()> body) {
    if (++calls == 3) throw std::bad_alloc();
    return std::thread([&finished, body = std::move(body)] {
      body();
      ++finished;
    });
  };
  CHECK_THROWS_AS(ThreadPool(5, start), std::bad_alloc);
  CHECK(finished.load() == 2);
}

TEST_CASE("The default starter runs a pool whose workers all take part",
          "[infrastructure][thread_pool]") {
  ThreadPool pool(3);
  REQUIRE(pool.num_workers() == 3);
  std::atomic<int> calls{0};
  pool.ForEach(30, [&](int, int) { ++calls; });
  CHECK(calls.load() == 30);
}

// Exit codes of the forked child below.
constexpr int kChildRefused = 0;      // ExternalError, message on the pipe
constexpr int kChildStarted = 1;      // the pool started: the limit did not bite
constexpr int kChildOtherError = 2;   // anything else
constexpr int kChildCannotDrop = 77;  // could not become an unprivileged user

TEST_CASE("Under a real process limit the pool fails with the system's reason",
          "[infrastructure][thread_pool]") {
  // The system counts threads against RLIMIT_NPROC per user, and root is
  // exempt, so as root the child first becomes the unprivileged uid 65534.
  int pipe_ends[2];
  REQUIRE(pipe(pipe_ends) == 0);
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    close(pipe_ends[0]);
    alarm(60);  // a hang kills the child with SIGALRM instead of the suite
    const rlimit limit{.rlim_cur = 4, .rlim_max = 4};
    if (setrlimit(RLIMIT_NPROC, &limit) != 0) _exit(kChildCannotDrop);
    if (geteuid() == 0 &&
        (setgroups(0, nullptr) != 0 || setgid(65534) != 0 || setuid(65534) != 0)) {
      _exit(kChildCannotDrop);
    }
    int code = kChildOtherError;
    std::string message;
    try {
      ThreadPool pool(64);
      code = kChildStarted;
    } catch (const ExternalError& e) {
      code = kChildRefused;
      message = e.what();
    } catch (const std::exception& e) {
      message = e.what();
    }
    const ssize_t written = write(pipe_ends[1], message.data(), message.size());
    _exit(written == static_cast<ssize_t>(message.size()) ? code : kChildOtherError);
  }
  close(pipe_ends[1]);
  std::string message;
  char buffer[512];
  for (ssize_t n; (n = read(pipe_ends[0], buffer, sizeof buffer)) > 0;) message.append(buffer, n);
  close(pipe_ends[0]);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  INFO("child message: " << message);
  REQUIRE(WIFEXITED(status));  // not killed by the alarm: no hang
  if (WEXITSTATUS(status) == kChildCannotDrop) {
    WARN("cannot lower RLIMIT_NPROC or become uid 65534 here; real-limit case not run");
    return;
  }
  CHECK(WEXITSTATUS(status) == kChildRefused);
  CHECK_THAT(message, Contains("of the 63 asked for (64 workers including the calling thread)"));
  CHECK_THAT(message, Contains(std::strerror(EAGAIN)));
}

}  // namespace
}  // namespace boptgmm
