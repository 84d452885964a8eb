// `bopt-gmm-bench simulation`: physics, control and episode throughput of the
// MuJoCo tasks on 1 and 2 threads. Every episode runs the full 600 control
// steps: the scripted demonstrator works the task with the success threshold
// raised out of reach and the workspace box widened, so it keeps
// pushing/pulling against the joint limit (contact-rich, the expensive case).

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "bench_commands.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/infrastructure/thread_pool_executor.h"

namespace boptgmm::bench {
namespace {

}  // namespace

int RunSimulation(int argc, char** argv) {
  int episodes = 40;
  std::vector<int> thread_counts = {1, 2};
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--episodes") == 0 && i + 1 < argc) {
      episodes = std::atoi(argv[++i]);
    } else if (std::strcmp(argv[i], "--threads") == 0 && i + 1 < argc) {
      thread_counts = {std::atoi(argv[++i])};
    } else {
      std::cout << "usage: bopt-gmm-bench simulation [--episodes N] [--threads M]\n"
                   "Full-length (600-step) episodes of each task; prints physics steps/s,\n"
                   "control steps/s, episodes/s, wall and CPU ms per episode, simulated/wall\n"
                   "time and the load average before and after.\n";
      return std::strcmp(argv[i], "--help") == 0 ? 0 : 2;
    }
  }
  if (episodes < 1) {
    std::cerr << "simulation: --episodes must be >= 1\n";
    return 2;
  }
  // On a shared machine the wall-clock figures depend on the load, so it is
  // printed next to them; CPU time per episode depends on it much less.
  const auto print_load = [](const char* when) {
    double load[3] = {0.0, 0.0, 0.0};
    if (getloadavg(load, 3) == 3) {
      std::cout << "load average " << when << ": " << std::fixed << std::setprecision(2)
                << load[0] << " " << load[1] << " " << load[2] << "\n";
    }
  };
  print_load("before");
  std::cout << "task     threads  episodes  substeps  physics_steps/s  control_steps/s  episodes/s  "
               "wall_ms/ep  cpu_ms/ep  sim/wall\n";
  for (const std::string& task : MujocoTaskNames()) {
    MujocoEnvironmentConfig config;
    config.task = DefaultTaskParameters(task);
    config.task.success_threshold = 1e3;  // out of reach: every episode runs the horizon
    config.task.workspace_low = Eigen::Vector3d::Constant(-10.0);
    config.task.workspace_high = Eigen::Vector3d::Constant(10.0);
    const auto factory = MakeMujocoEnvironmentFactory(config);
    const MujocoTaskParameters demo_task = DefaultTaskParameters(task);
    const ControllerFactory demonstrators = [&] { return MakeScriptedDemonstrator(demo_task); };
    const double period = factory->info().control_period.count();
    const int substeps = factory->info().simulation_substeps;
    for (int threads : thread_counts) {
      ThreadPoolExecutor executor(threads);
      // Warm-up: page in the model and build the per-worker environments' caches.
      RunEpisodes(*factory, demonstrators, EpisodeSeeds(1, threads), executor);
      const std::clock_t cpu_start = std::clock();
      const auto start = std::chrono::steady_clock::now();
      const auto outcomes = RunEpisodes(*factory, demonstrators, EpisodeSeeds(2, episodes), executor);
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
      long long control_steps = 0;
      for (const EpisodeOutcome& o : outcomes) control_steps += o.steps;
      const double simulated = static_cast<double>(control_steps) * period;
      std::cout << std::left << std::setw(9) << task << std::setw(9) << threads << std::setw(10)
                << episodes << std::setw(10) << substeps << std::fixed << std::setprecision(0)
                << std::setw(17) << static_cast<double>(control_steps) * substeps / wall
                << std::setw(17) << control_steps / wall << std::setprecision(1) << std::setw(12)
                << episodes / wall << std::setprecision(2) << std::setw(12)
                << 1e3 * wall / episodes * threads << std::setw(11) << 1e3 * cpu / episodes
                << std::setprecision(0) << simulated / wall << "\n";
      if (control_steps != static_cast<long long>(episodes) * factory->info().horizon) {
        std::cout << "  (note: " << control_steps << " control steps, not "
                  << episodes * factory->info().horizon << ": some episodes ended early)\n";
      }
    }
  }
  print_load("after");
  std::cout << "(wall_ms/ep is per worker: wall time x threads / episodes; cpu_ms/ep is process\n"
               " CPU time / episodes; physics steps = control steps x the model's substeps)\n";
  return 0;
}

}  // namespace boptgmm::bench
