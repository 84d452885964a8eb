// `bopt-gmm-bench render`: time per frame of the MuJoCo scene camera (EGL,
// Mesa's surfaceless platform) at 640x480 and 1280x720 per task, with and
// without pixel noise, and the throughput of two cameras on two threads.
// The frames show a scripted demonstration, so the end effector and the
// object's joints move as in a real episode.

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iomanip>
#include <iostream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "bench_args.h"
#include "bench_commands.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/adapters/mujoco/scene_camera.h"
#include "boptgmm/application/episodes.h"

namespace boptgmm::bench {
namespace {

// A 10 x 10 stand-in for a tag image (white border, checkered inside): the
// benchmark needs pixels, not decodable codes.
std::vector<std::uint8_t> Pattern(int phase) {
  std::vector<std::uint8_t> image(100, 255);
  for (int r = 1; r < 9; ++r) {
    for (int c = 1; c < 9; ++c) {
      image[static_cast<std::size_t>(r * 10 + c)] = (r + c + phase) % 2 == 0 ? 0 : 255;
    }
  }
  return image;
}

std::vector<Observation> Demonstration(const MujocoTaskParameters& task) {
  MujocoEnvironmentConfig config;
  config.task = task;
  auto environment = MakeMujocoEnvironmentFactory(config)->Create();
  auto demonstrator = MakeScriptedDemonstrator(task);
  const EpisodeOutcome outcome = RunEpisode(*environment, *demonstrator, 1, {.record_trajectory = true});
  std::vector<Observation> observations;
  for (const auto& step : outcome.trajectory) observations.push_back(step.observation);
  return observations;
}

double LoadAverage() {
  double load[1] = {0.0};
  return getloadavg(load, 1) == 1 ? load[0] : std::nan("");
}

struct Timing {
  double wall_ms = 0.0;
  double cpu_ms = 0.0;
};

// Renders `frames` frames along the demonstration (after 3 untimed ones).
Timing TimeFrames(SceneCamera& camera, const std::vector<Observation>& demo, int frames) {
  CameraFrame frame;
  for (int i = 0; i < 3; ++i) camera.Render(1, demo[static_cast<std::size_t>(i) % demo.size()], i, &frame);
  const std::clock_t cpu_start = std::clock();
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < frames; ++i) {
    camera.Render(1, demo[static_cast<std::size_t>(i) % demo.size()], i, &frame);
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  return {1e3 * wall / frames, 1e3 * cpu / frames};
}

}  // namespace

int RunRender(int argc, char** argv) {
  int frames = 100;
  std::vector<std::string> tasks = MujocoTaskNames();
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--frames") == 0 && has_value &&
        ParseInt(argv[i + 1], 1, 1000000, &frames)) {
      ++i;
    } else if (std::strcmp(argv[i], "--task") == 0 && has_value) {
      tasks = {argv[++i]};
    } else {
      std::cout << "usage: bopt-gmm-bench render [--frames N (1..1000000)] [--task T]\n"
                   "Scene camera frames (EGL, Mesa surfaceless) per task at 640x480 and\n"
                   "1280x720: setup ms, wall and CPU ms per frame with pixel noise 2 and 0,\n"
                   "and frames/s of two cameras rendering on two threads at once.\n";
      return std::strcmp(argv[i], "--help") == 0 ? 0 : 2;
    }
  }
  // The machine's load distorts wall times: it is printed with them.
  const double load_before = LoadAverage();
  std::cout << "task     size       setup_ms  wall_ms/frame  cpu_ms/frame  noise 0: wall_ms  cpu_ms  "
               "2 threads frames/s\n";
  for (const std::string& name : tasks) {
    const MujocoTaskParameters task = DefaultTaskParameters(name);
    const std::vector<Observation> demo = Demonstration(task);
    for (const auto& [width, height] : {std::pair{640, 480}, std::pair{1280, 720}}) {
      MujocoSceneCameraConfig config;
      config.environment.task = task;
      config.width = width;
      config.height = height;
      config.static_tag_image = Pattern(0);
      config.moving_tag_image = Pattern(1);
      const auto setup_start = std::chrono::steady_clock::now();
      auto camera = MakeMujocoSceneCamera(config);
      const double setup =
          1e3 * std::chrono::duration<double>(std::chrono::steady_clock::now() - setup_start).count();
      const Timing noisy = TimeFrames(*camera, demo, frames);
      config.pixel_noise = 0.0;
      auto quiet_camera = MakeMujocoSceneCamera(config);
      const Timing quiet = TimeFrames(*quiet_camera, demo, frames);

      // Two cameras, two threads, at once.
      auto second = MakeMujocoSceneCamera(config);
      const auto start = std::chrono::steady_clock::now();
      std::thread a([&] { TimeFrames(*quiet_camera, demo, frames); });
      std::thread b([&] { TimeFrames(*second, demo, frames); });
      a.join();
      b.join();
      const double both =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

      std::cout << std::left << std::setw(9) << name << std::setw(11)
                << (std::to_string(width) + "x" + std::to_string(height)) << std::right
                << std::fixed << std::setprecision(1) << std::setw(8) << setup << std::setw(15)
                << noisy.wall_ms << std::setw(14) << noisy.cpu_ms << std::setw(18) << quiet.wall_ms
                << std::setw(8) << quiet.cpu_ms << std::setw(21) << 2.0 * (frames + 3) / both << "\n";
    }
  }
  std::cout << "load average (1 min): " << std::setprecision(2) << load_before << " before, "
            << LoadAverage() << " after\n";
  return 0;
}

}  // namespace boptgmm::bench
