// `bopt-gmm-bench dds`: the control loop over DDS on loopback, against a
// bopt-gmm-simbot process in lock-step and in real time. Reports the latency
// from a complete state sample's arrival (the moment the waitset woke with
// it) to the answering command's dds_write returning, p50/p99/max; in real
// time also the loop's period jitter (intervals between arrivals, and
// between the robot's stamps); and the heap allocations per Step in this
// process (the simbot is another process, so they are the client's and its
// Cyclone's only).

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <string>
#include <thread>
#include <vector>

#include "bench_args.h"
#include "bench_commands.h"
#include "boptgmm/adapters/dds/dds_robot.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/episodes.h"
// The test suite's malloc/operator new counter, compiled into this program too.
#include "allocation_counter.h"

namespace boptgmm::bench {
namespace {

// Keeps Cyclone on the loopback interface (multicast discovery there), as
// the integration tests do.
constexpr const char* kLoopback =
    "<CycloneDDS><Domain><General><Interfaces>"
    "<NetworkInterface name=\"lo\" multicast=\"true\"/>"
    "</Interfaces><AllowMulticast>spdp</AllowMulticast></General></Domain></CycloneDDS>";

struct Options {
  int lock_step_episodes = 20;
  int real_time_episodes = 2;
  double time_scale = 1.0;
  int domain = 120;
  // Robot-loss scenario: repetitions of each way of losing the robot, and
  // the episode step after which it is lost.
  int loss_repetitions = 0;
  int loss_after_steps = 30;
};

// bopt-gmm-simbot next to this program, killed with the object.
class Simbot {
 public:
  // `extra` is appended to the simbot's arguments (a --fault).
  Simbot(const Options& options, bool real_time, const std::string& name_space = "bench",
         const std::vector<std::string>& extra = {}) {
    const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe");
    std::vector<std::string> words = {(self.parent_path() / "bopt-gmm-simbot").string(),
                                      "--task",
                                      "drawer",
                                      "--dds-domain",
                                      std::to_string(options.domain),
                                      "--namespace",
                                      name_space,
                                      "--dds-config",
                                      kLoopback,
                                      "--mode",
                                      real_time ? "real-time" : "lock-step",
                                      "--time-scale",
                                      real_time ? std::to_string(options.time_scale) : "1"};
    words.insert(words.end(), extra.begin(), extra.end());
    std::vector<char*> argv;
    for (std::string& word : words) argv.push_back(word.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ == 0) {
      const int null = open("/dev/null", O_RDWR);
      dup2(null, STDIN_FILENO);
      dup2(null, STDOUT_FILENO);
      execv(argv[0], argv.data());
      _exit(127);
    }
  }
  ~Simbot() {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  Simbot(const Simbot&) = delete;
  Simbot& operator=(const Simbot&) = delete;

  // kill -9, as a crash or a pulled cable would end it.
  void KillNow() {
    kill(pid_, SIGKILL);
    waitpid(pid_, nullptr, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

double Percentile(std::vector<double> values, double p) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const auto at = static_cast<std::size_t>(std::ceil(p * static_cast<double>(values.size()))) - 1;
  return values[std::min(at, values.size() - 1)];
}

void PrintSpread(const char* what, const std::vector<double>& microseconds) {
  std::cout << "  " << std::left << std::setw(34) << what << std::right << std::fixed
            << std::setprecision(1) << " n=" << std::setw(6) << microseconds.size()
            << "  p50 " << std::setw(8) << Percentile(microseconds, 0.50) << " us  p99 "
            << std::setw(8) << Percentile(microseconds, 0.99) << " us  max " << std::setw(8)
            << Percentile(microseconds, 1.0) << " us\n";
}

// The optimiser side's configuration for the drawer simbot in `name_space`
// (default timeouts: state_timeout 0.15 s).
DdsRobotConfig DrawerConfig(const Options& options, const std::string& name_space) {
  const MujocoTaskParameters task = DefaultTaskParameters("drawer");
  const MujocoControllerParameters controller;
  DdsRobotConfig config;
  config.domain_id = options.domain;
  config.namespaces = {name_space};
  config.cyclone_config = kLoopback;
  config.robot_timeout = std::chrono::duration<double>(30.0);
  config.expected = {.name = task.name,
                     .horizon = controller.horizon,
                     .control_period = std::chrono::duration<double>(1.0 / controller.control_rate_hz),
                     .success_threshold = task.success_threshold,
                     .progress_unit = task.progress_unit};
  return config;
}

// Nanoseconds on the steady clock, as DdsLoopTimings records them.
std::int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// How the robot is lost in the loss scenario.
enum class Loss { kKill, kDropState, kFaultStatus };

// Loses a real-time drawer simbot after options.loss_after_steps steps of
// an episode, options.loss_repetitions times (a fresh simbot and environment
// each, in a namespace of its own); prints the wall time from the last state
// sample's arrival (and, for a kill, from the kill) to Step returning
// kAborted, p50/max.
int MeasureLoss(const Options& options, Loss loss) {
  const char* names[] = {"kill -9 of the simbot", "simbot drop-state fault",
                         "simbot fault status"};
  const std::string after = ":after=" + std::to_string(options.loss_after_steps);
  std::vector<double> from_last_state_ms;
  std::vector<double> from_kill_ms;
  std::string message;
  int not_aborted = 0;
  for (int r = 0; r < options.loss_repetitions; ++r) {
    const std::string name_space = "loss" + std::to_string(static_cast<int>(loss)) + "_" +
                                   std::to_string(r);
    std::vector<std::string> fault;
    if (loss == Loss::kDropState) fault = {"--fault", "drop-state" + after + ",ms=5000"};
    if (loss == Loss::kFaultStatus) fault = {"--fault", "fault-status" + after + ",message=bench"};
    Simbot simbot(options, /*real_time=*/true, name_space, fault);
    DdsLoopTimings timings;
    timings.samples.reserve(1000);
    DdsRobotConfig config = DrawerConfig(options, name_space);
    config.timings = &timings;
    const auto environment = MakeDdsEnvironmentFactory(config)->Create();
    environment->Reset(static_cast<std::uint64_t>(200 + r));
    std::int64_t killed_ns = 0;
    StepResult result;
    for (int k = 0;; ++k) {
      if (loss == Loss::kKill && k == options.loss_after_steps) {
        killed_ns = SteadyNowNs();
        simbot.KillNow();
      }
      result = environment->Step(Eigen::Vector3d::Zero());
      if (result.status != EpisodeStatus::kRunning) break;
    }
    const std::int64_t returned_ns = SteadyNowNs();
    if (result.status != EpisodeStatus::kAborted || timings.samples.empty()) {
      ++not_aborted;
      continue;
    }
    if (message.empty()) message = environment->FailureMessage();
    from_last_state_ms.push_back(1e-6 *
                                 static_cast<double>(returned_ns - timings.samples.back().arrival_ns));
    if (killed_ns != 0) from_kill_ms.push_back(1e-6 * static_cast<double>(returned_ns - killed_ns));
  }
  std::cout << names[static_cast<int>(loss)] << " after " << options.loss_after_steps
            << " steps (real time, state_timeout 0.15 s): " << from_last_state_ms.size()
            << " aborted, " << not_aborted << " not aborted\n";
  std::cout << "  first message: " << message << "\n";
  const auto print = [](const char* what, const std::vector<double>& ms) {
    std::cout << "  " << std::left << std::setw(34) << what << std::right << std::fixed
              << std::setprecision(1) << " n=" << std::setw(3) << ms.size() << "  p50 "
              << std::setw(6) << Percentile(ms, 0.50) << " ms  max " << std::setw(6)
              << Percentile(ms, 1.0) << " ms\n";
  };
  print("last state arrival -> kAborted", from_last_state_ms);
  if (loss == Loss::kKill) print("kill -> kAborted", from_kill_ms);
  return not_aborted == 0 ? 0 : 1;
}

// Runs `episodes` drawer episodes of the scripted demonstrator against a
// simbot; prints the loop's figures.
int Measure(const Options& options, bool real_time, int episodes) {
  Simbot simbot(options, real_time);
  DdsLoopTimings timings;
  timings.samples.reserve(static_cast<std::size_t>(episodes) * 700);
  const MujocoTaskParameters task = DefaultTaskParameters("drawer");
  DdsRobotConfig config = DrawerConfig(options, "bench");
  config.timings = &timings;
  const auto environment = MakeDdsEnvironmentFactory(config)->Create();
  const auto demonstrator = MakeScriptedDemonstrator(task);
  std::int64_t allocations = 0;
  long steps = 0;
  int aborted = 0;
  // Where each episode's samples start in `timings`: the first robot tick
  // after a reset comes at any phase of the robot's clock, so the interval
  // from the step-0 state is not a period.
  std::vector<std::size_t> episode_starts;
  for (int e = 0; e < episodes; ++e) {
    episode_starts.push_back(timings.samples.size());
    const Observation first = environment->Reset(static_cast<std::uint64_t>(100 + e));
    demonstrator->Begin(static_cast<std::uint64_t>(100 + e), first);
    Observation now = first;
    testing::ScopedAllocationCount count;
    for (;;) {
      const StepResult result = environment->Step(demonstrator->Command(now));
      ++steps;
      now = result.observation;
      if (result.status != EpisodeStatus::kRunning) {
        if (result.status == EpisodeStatus::kAborted) {
          ++aborted;
          std::cout << "  (episode " << e << " aborted: " << environment->FailureMessage() << ")\n";
        }
        break;
      }
    }
    count.Stop();
    allocations += count.count();
  }
  const double period_us = 1e6 * config.expected.control_period.count();
  std::vector<double> latency;
  std::vector<double> arrival_jitter;
  std::vector<double> stamp_jitter;
  for (std::size_t i = 0; i < timings.samples.size(); ++i) {
    const DdsLoopTimings::Sample& s = timings.samples[i];
    latency.push_back(1e-3 * static_cast<double>(s.written_ns - s.arrival_ns));
    // Intervals within an episode, from its step-1 state on.
    const bool first_two = std::find(episode_starts.begin(), episode_starts.end(), i) !=
                               episode_starts.end() ||
                           std::find(episode_starts.begin(), episode_starts.end(), i - 1) !=
                               episode_starts.end();
    if (i == 0 || first_two) continue;
    const DdsLoopTimings::Sample& before = timings.samples[i - 1];
    const double stamp_step_us = 1e-3 * static_cast<double>(s.stamp_ns - before.stamp_ns);
    const double wall_period_us = period_us / (real_time ? options.time_scale : 1.0);
    arrival_jitter.push_back(
        std::abs(1e-3 * static_cast<double>(s.arrival_ns - before.arrival_ns) - wall_period_us));
    stamp_jitter.push_back(std::abs(stamp_step_us - period_us));
  }
  std::cout << (real_time ? "real-time simbot" : "lock-step simbot");
  if (real_time) std::cout << " (time scale " << options.time_scale << ")";
  std::cout << ": " << episodes << " episodes, " << steps << " steps, " << aborted
            << " aborted\n";
  PrintSpread("state arrival -> dds_write returned", latency);
  if (real_time) {
    PrintSpread("|arrival interval - period|", arrival_jitter);
    PrintSpread("|stamp interval - period| (robot)", stamp_jitter);
  }
  // The counter sees every thread: the heartbeat thread's writes (10 Hz)
  // are in this figure too.
  const double seconds = 1e-9 * static_cast<double>(timings.samples.back().written_ns -
                                                     timings.samples.front().arrival_ns);
  std::cout << "  heap allocations in this process during the steps: " << allocations << " in "
            << steps << " steps (" << std::setprecision(3)
            << static_cast<double>(allocations) / static_cast<double>(steps)
            << " per step), over " << std::setprecision(1) << seconds << " s of heartbeats at 10 Hz"
            << " (about " << std::setprecision(0) << 10.0 * seconds << " writes)\n";
  return 0;
}

}  // namespace

int RunDds(int argc, char** argv) {
  Options options;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    const bool has_value = i + 1 < argc;
    if (arg == "--episodes" && has_value &&
        ParseInt(argv[++i], 0, 100000, &options.lock_step_episodes)) {
      continue;
    }
    if (arg == "--real-time-episodes" && has_value &&
        ParseInt(argv[++i], 0, 1000, &options.real_time_episodes)) {
      continue;
    }
    if (arg == "--loss" && has_value && ParseInt(argv[++i], 0, 1000, &options.loss_repetitions)) {
      continue;
    }
    if (arg == "--loss-after" && has_value &&
        ParseInt(argv[++i], 1, 500, &options.loss_after_steps)) {
      continue;
    }
    if (arg == "--domain" && has_value && ParseInt(argv[++i], 0, 232, &options.domain)) continue;
    if (arg == "--time-scale" && has_value) {
      options.time_scale = std::atof(argv[++i]);
      if (options.time_scale > 0.0 && options.time_scale <= 100.0) continue;
    }
    std::cout << "usage: bopt-gmm-bench dds [--episodes N] [--real-time-episodes M]\n"
                 "                          [--time-scale X] [--domain D]\n"
                 "                          [--loss R] [--loss-after S]\n"
                 "Drawer episodes of the scripted demonstrator over DDS on loopback against\n"
                 "bopt-gmm-simbot (next to this program): N in lock-step (default 20), then M\n"
                 "in real time (default 2, 20 s each at time scale 1). Prints the latency from\n"
                 "a state's arrival to the command's write returning, the real-time loop's\n"
                 "period jitter, and heap allocations per step in this process.\n"
                 "With --loss R: R times each, a real-time simbot is lost after S steps of an\n"
                 "episode (default 30) by kill -9, its drop-state fault and a fault status;\n"
                 "prints the wall time from the last state's arrival (and the kill) to Step\n"
                 "returning kAborted, p50/max.\n";
    return arg == "--help" ? 0 : 2;
  }
  double load[3] = {0.0, 0.0, 0.0};
  if (getloadavg(load, 3) == 3) std::cout << "load average before: " << load[0] << "\n";
  int code = 0;
  if (options.lock_step_episodes > 0) {
    code = Measure(options, /*real_time=*/false, options.lock_step_episodes);
  }
  if (code == 0 && options.real_time_episodes > 0) {
    ++options.domain;  // a fresh domain: the lock-step simbot is gone
    code = Measure(options, /*real_time=*/true, options.real_time_episodes);
  }
  if (code == 0 && options.loss_repetitions > 0) {
    options.domain += 2;  // a fresh domain for the lost robots
    for (const Loss loss : {Loss::kKill, Loss::kDropState, Loss::kFaultStatus}) {
      code = std::max(code, MeasureLoss(options, loss));
    }
  }
  if (getloadavg(load, 3) == 3) std::cout << "load average after: " << load[0] << "\n";
  return code;
}

}  // namespace boptgmm::bench
