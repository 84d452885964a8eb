// `bopt-gmm-bench tags`: the AprilTag sensor's per-frame core on synthetic
// frames rendered at known poses — detection + pose time per 640×480 and
// 1280×720 frame on one core, frames per second on 1 and 2 threads (each
// with its own TagMeasurer), and the accuracy over the working range per
// distance band and per pose method (with and without the corner
// refinement), as error distributions.

#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <numbers>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "apriltag_sensor_internal.h"
#include "bench_args.h"
#include "bench_commands.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/application/ports/environment.h"
#include "synthetic_tags.h"
#include "synthetic_video.h"
#include "tag_measurer.h"

namespace boptgmm::bench {
namespace {

using Stopwatch = std::chrono::steady_clock;
using testing::SyntheticSceneOptions;
using testing::TagPairCase;
constexpr double kDegree = std::numbers::pi / 180.0;

struct Arguments {
  int repeats = 40;        // timed frames per size
  int threads = 2;         // for the throughput figure
  double tag_size = 0.08;  // black square (m)
  bool accuracy = true;
  double quad_decimate = 1.0;  // detector.quad_decimate of every measurer
  bool live = false;           // the live sensor on 30 fps recordings instead
  std::string scratch = "/tmp";  // where --live writes its videos
};

void PrintHelp() {
  std::cout << "usage: bopt-gmm-bench tags [--repeats N] [--threads T] [--tag-size M] [--quad-decimate D]\n"
               "                            [--no-accuracy] [--live [--scratch DIR]]\n\n"
               "Times TagMeasurer::Measure (detection + pose of two tags) on synthetic 640x480 and\n"
               "1280x720 frames (N frames each, default 40) on one thread, frames/s on 1 and T\n"
               "threads (default 2, each with its own measurer), then measures reference, displaced\n"
               "and turned frames over 0.3-1.5 m and view angles up to 60 degrees with both pose\n"
               "methods, with and without the corner refinement, and prints the error\n"
               "distributions (median, 95th percentile, max) per distance band. --quad-decimate D\n"
               "(default 1) is the detector's: quads found on the image decimated by D, corners\n"
               "refined on the full one.\n\n"
               "--live [--scratch DIR]: instead, writes 150-frame 30 fps videos of the typical\n"
               "frames (640x480 and 1280x720; MJPG as an MJPEG camera sends them, Y800\n"
               "uncompressed as a YUYV camera does; into DIR, default /tmp, removed after) and\n"
               "runs the live sensor on them paced at 30 fps, as a V4L2 camera delivers, with 1\n"
               "and T detection threads: captured, measured and dropped frames, measured\n"
               "frames/s, and whether the last window is a valid measurement.\n";
}

CameraIntrinsics Camera(int width, int height, double f) {
  CameraIntrinsics k;
  k.width = width;
  k.height = height;
  k.fx = f;
  k.fy = f;
  k.cx = (width - 1) / 2.0;
  k.cy = (height - 1) / 2.0;
  return k;
}

CameraIntrinsics Vga() { return Camera(640, 480, 600.0); }
CameraIntrinsics Hd() { return Camera(1280, 720, 900.0); }

AprilTagSensorConfig Config(const CameraIntrinsics& intrinsics, double tag_size, PoseMethod method,
                            double quad_decimate) {
  AprilTagSensorConfig config;
  config.detector.quad_decimate = quad_decimate;
  config.intrinsics = intrinsics;
  config.static_tag = {0, tag_size};
  config.moving_tag = {1, tag_size};
  config.pose_method = method;
  return config;
}

CameraFrame Render(const CameraIntrinsics& intrinsics, std::vector<testing::SyntheticTag> tags, std::uint64_t seed) {
  SyntheticSceneOptions scene;
  scene.intrinsics = intrinsics;
  scene.tags = std::move(tags);
  scene.blur_sigma = 0.8;
  scene.noise_sigma = 2.0;
  scene.seed = seed;
  CameraFrame frame;
  testing::RenderSyntheticTags(scene, &frame);
  return frame;
}

// CPU time of the calling thread (s): wall time on a shared machine counts
// the other jobs' time slices too.
double ThreadCpuSeconds() {
  timespec now{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &now);
  return static_cast<double>(now.tv_sec) + 1e-9 * static_cast<double>(now.tv_nsec);
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double at = q * (values.size() - 1);
  const std::size_t low = static_cast<std::size_t>(std::floor(at));
  const std::size_t high = std::min(values.size() - 1, low + 1);
  return values[low] + (at - low) * (values[high] - values[low]);
}

// A few frames at typical poses of the size (two tags each).
std::vector<CameraFrame> TypicalFrames(const CameraIntrinsics& intrinsics, double tag_size) {
  std::vector<CameraFrame> frames;
  std::uint64_t seed = 1;
  for (const double distance : {0.6, 0.9}) {
    for (const double yaw : {-30.0, 20.0}) {
      const TagPairCase c = testing::MakeTagPairCase(distance, yaw * kDegree, 10.0 * kDegree, false, tag_size);
      frames.push_back(Render(intrinsics, {c.static_tag, c.moving_reference}, seed++));
    }
  }
  return frames;
}

void TimeFrames(const Arguments& args) {
  std::cout << "time per frame, one thread (detection + pose of 2 tags, " << args.repeats << " frames):\n";
  std::cout << "  size       method    refine  median_ms  p95_ms  mean_ms  cpu_median_ms  frames/s(1 thread)  frames/s("
            << args.threads << " threads)\n";
  for (const CameraIntrinsics& intrinsics : {Vga(), Hd()}) {
    const std::vector<CameraFrame> frames = TypicalFrames(intrinsics, args.tag_size);
    for (const PoseMethod method : {PoseMethod::kAprilTag, PoseMethod::kIppe}) {
      for (const bool refine : {false, true}) {
        const AprilTagSensorConfig config = Config(intrinsics, args.tag_size, method, args.quad_decimate);
        vision::TagMeasurer measurer(config, refine);
        FrameReport report;
        measurer.Measure(frames[0], &report);  // warm-up
        std::vector<double> ms;
        std::vector<double> cpu_ms;
        const auto started = Stopwatch::now();
        for (int i = 0; i < args.repeats; ++i) {
          const auto t0 = Stopwatch::now();
          const double cpu0 = ThreadCpuSeconds();
          measurer.Measure(frames[static_cast<std::size_t>(i) % frames.size()], &report);
          cpu_ms.push_back(1e3 * (ThreadCpuSeconds() - cpu0));
          ms.push_back(std::chrono::duration<double, std::milli>(Stopwatch::now() - t0).count());
          if (report.problem != SensingProblem::kNone) std::cerr << "  (a timed frame was not valid)\n";
        }
        const double one_thread_fps =
            args.repeats / std::chrono::duration<double>(Stopwatch::now() - started).count();
        // T threads, each with its own measurer, over the same frames.
        std::atomic<int> next{0};
        const int total = args.repeats * args.threads;
        const auto parallel_started = Stopwatch::now();
        std::vector<std::thread> workers;
        for (int t = 0; t < args.threads; ++t) {
          workers.emplace_back([&, t] {
            vision::TagMeasurer own(config, refine);
            FrameReport own_report;
            for (int i = next++; i < total; i = next++) {
              own.Measure(frames[static_cast<std::size_t>(i + t) % frames.size()], &own_report);
            }
          });
        }
        for (std::thread& worker : workers) worker.join();
        const double parallel_fps =
            total / std::chrono::duration<double>(Stopwatch::now() - parallel_started).count();
        double mean = 0.0;
        for (const double value : ms) mean += value / ms.size();
        std::cout << "  " << std::setw(4) << intrinsics.width << "x" << std::left << std::setw(5) << intrinsics.height
                  << std::right << "  " << std::left << std::setw(8)
                  << (method == PoseMethod::kIppe ? "ippe" : "apriltag") << std::right << "  " << std::setw(6)
                  << (refine ? "yes" : "no") << std::fixed << std::setprecision(2) << "  " << std::setw(9)
                  << Quantile(ms, 0.5) << "  " << std::setw(6) << Quantile(ms, 0.95) << "  " << std::setw(7) << mean
                  << "  " << std::setw(13) << Quantile(cpu_ms, 0.5) << "  " << std::setprecision(1) << std::setw(18) << one_thread_fps << "  " << std::setw(18)
                  << parallel_fps << "\n";
      }
    }
  }
}

// The live sensor (capture thread + detection threads) on a paced 30 fps
// recording of realistic frames: whether detection keeps up.
int Live(const Arguments& args) {
  constexpr int kFrames = 150;
  std::cout << "live sensor on " << kFrames << "-frame 30 fps videos of the typical frames, paced "
            << "(delivered at their frame times, a frame still waiting when the next arrives is dropped);\n"
            << "MJPG as an MJPEG camera sends them (JPEG smooths the pixel noise), Y800 uncompressed as a\n"
            << "YUYV camera does:\n"
            << "  size      codec  threads  captured  measured  dropped  wall_s  measured_frames/s  last window\n";
  for (const CameraIntrinsics& intrinsics : {Vga(), Hd()}) {
    for (const std::string codec : {"MJPG", "Y800"}) {
      const std::string path =
          args.scratch + "/bopt-gmm-bench-live-" + std::to_string(intrinsics.width) + "-" + codec + ".avi";
      if (!testing::WriteSyntheticVideo(path, TypicalFrames(intrinsics, args.tag_size), kFrames, 30.0, codec)) {
        std::cerr << "bopt-gmm-bench tags: cannot write " << path << " (OpenCV's FFmpeg writer, " << codec << ")\n";
        return 1;
      }
      for (const int threads : {1, args.threads}) {
        AprilTagSensorConfig config = Config(intrinsics, args.tag_size, PoseMethod::kIppe, args.quad_decimate);
        config.camera.uri = "video:" + path;
        config.camera.paced = true;
        config.detection_threads = threads;
        const auto sensor = MakeAprilTagSensorFactory(config)->Create(0);
        const auto began = Stopwatch::now();
        Observation observation;
        (void)sensor->Start(1, observation);
        vision::LiveSensorCounts counts;
        for (int wait = 0; wait < 12000; ++wait) {  // at most 120 s
          counts = vision::CountsOf(*sensor);
          if (counts.source_ended && counts.measured + counts.dropped == counts.captured) break;
          std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        const double seconds = std::chrono::duration<double>(Stopwatch::now() - began).count();
        // The last frames must be valid measurements, or the rate means nothing.
        const SuccessMeasurement end = sensor->Finish(observation);
        std::cout << "  " << std::setw(4) << intrinsics.width << "x" << std::left << std::setw(5)
                  << intrinsics.height << std::right << "  " << codec << "  " << std::setw(7) << threads << "  "
                  << std::setw(8) << counts.captured << "  " << std::setw(8) << counts.measured << "  "
                  << std::setw(7) << counts.dropped << std::fixed << std::setprecision(2) << "  " << std::setw(6)
                  << seconds << std::setprecision(1) << "  " << std::setw(17) << counts.measured / seconds << "  "
                  << (end.valid ? "valid" : "INVALID: " + sensor->Explain(end)) << "\n";
      }
      std::remove(path.c_str());
    }
  }
  return 0;
}

struct Variant {
  PoseMethod method;
  bool refine;
  const char* name;
};

struct Samples {
  std::vector<double> displacement_mm;  // |measured − true| displacement progress
  std::vector<double> angle_deg;        // |measured − true| rotation progress
  std::vector<double> position_mm;      // ‖p̂ − p‖ of the relative pose, per frame
  std::vector<double> rotation_deg;     // angle of R̂ Rᵀ, per frame
  int frames = 0;
  int invalid = 0;
};

void AddPoseErrors(const FrameReport& report, const testing::SyntheticTag& static_tag,
                   const testing::SyntheticTag& moving_tag, Samples* samples) {
  Eigen::Matrix3d R;
  Eigen::Vector3d p;
  testing::RelativePose(static_tag, moving_tag, &R, &p);
  samples->position_mm.push_back(1e3 * (report.p_static_moving - p).norm());
  samples->rotation_deg.push_back(Eigen::AngleAxisd(report.R_static_moving * R.transpose()).angle() / kDegree);
}

void Accuracy(const Arguments& args) {
  struct BandSpec {
    const char* name;
    CameraIntrinsics intrinsics;
    std::vector<double> distances;
  };
  const std::vector<BandSpec> bands = {{"0.30-0.60 m, 640x480", Vga(), {0.3, 0.4, 0.5, 0.6}},
                                       {"0.70-0.90 m, 640x480", Vga(), {0.7, 0.8, 0.9}},
                                       {"1.0-1.5 m, 640x480", Vga(), {1.0, 1.25, 1.5}},
                                       {"1.0-1.5 m, 1280x720", Hd(), {1.0, 1.25, 1.5}}};
  const std::vector<Variant> variants = {{PoseMethod::kAprilTag, true, "apriltag"},
                                         {PoseMethod::kIppe, true, "ippe"},
                                         {PoseMethod::kAprilTag, false, "apriltag, raw corners"},
                                         {PoseMethod::kIppe, false, "ippe, raw corners"}};
  std::vector<std::pair<double, double>> angles;
  for (const double yaw : {-60.0, -45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0, 60.0}) {
    for (const double pitch : {-30.0, 0.0, 30.0}) {
      if (std::acos(std::cos(yaw * kDegree) * std::cos(pitch * kDegree)) <= 60.0 * kDegree + 1e-9) {
        angles.emplace_back(yaw, pitch);
      }
    }
  }
  std::cout << std::defaultfloat << "\naccuracy per frame (tag size " << args.tag_size << " m, blur sigma 0.8 px, noise sigma 2 grey levels; "
            << angles.size() << " view angles up to 60 deg per distance; displacement 30 mm, rotation 25 deg about\n"
            << "an oblique hinge axis; progress errors are from one reference and one moved frame):\n";
  std::cout << "  band                  method                 frames invalid | displacement mm     | angle deg          "
               "| rel. position mm      | rel. rotation deg\n"
            << "                                                              | median  p95    max  | median  p95   max  "
               "| median  p95    max   | median  p95   max\n";
  std::uint64_t seed = 1000;
  for (const BandSpec& band : bands) {
    std::vector<Samples> samples(variants.size());
    for (const double distance : band.distances) {
      for (const auto& [yaw, pitch] : angles) {
        const TagPairCase shift = testing::MakeTagPairCase(distance, yaw * kDegree, pitch * kDegree, false, args.tag_size);
        const TagPairCase turn = testing::MakeTagPairCase(distance, yaw * kDegree, pitch * kDegree, true, args.tag_size);
        const CameraFrame reference = Render(band.intrinsics, {shift.static_tag, shift.moving_reference}, ++seed);
        const CameraFrame shifted = Render(band.intrinsics, {shift.static_tag, shift.moving_moved}, ++seed);
        const CameraFrame turned = Render(band.intrinsics, {turn.static_tag, turn.moving_moved}, ++seed);
        for (std::size_t v = 0; v < variants.size(); ++v) {
          AprilTagSensorConfig config = Config(band.intrinsics, args.tag_size, variants[v].method, args.quad_decimate);
          vision::TagMeasurer measurer(config, variants[v].refine);
          FrameReport r0, r1, r2;
          measurer.Measure(reference, &r0);
          measurer.Measure(shifted, &r1);
          measurer.Measure(turned, &r2);
          Samples& s = samples[v];
          s.frames += 3;
          for (const FrameReport* r : {&r0, &r1, &r2}) s.invalid += r->problem != SensingProblem::kNone;
          if (r0.problem != SensingProblem::kNone) continue;
          AddPoseErrors(r0, shift.static_tag, shift.moving_reference, &s);
          if (r1.problem == SensingProblem::kNone) {
            config.measure = ProgressMeasure::kDisplacement;
            config.axis = shift.axis;
            const double d = vision::ProgressBetween(config, r0.R_static_moving, r0.p_static_moving,
                                                     r1.R_static_moving, r1.p_static_moving);
            s.displacement_mm.push_back(1e3 * std::abs(d - shift.motion));
            AddPoseErrors(r1, shift.static_tag, shift.moving_moved, &s);
          }
          if (r2.problem == SensingProblem::kNone) {
            config.measure = ProgressMeasure::kRotation;
            config.axis = turn.axis;
            const double a = vision::ProgressBetween(config, r0.R_static_moving, r0.p_static_moving,
                                                     r2.R_static_moving, r2.p_static_moving);
            s.angle_deg.push_back(std::abs(a - turn.motion) / kDegree);
            AddPoseErrors(r2, turn.static_tag, turn.moving_moved, &s);
          }
        }
      }
    }
    for (std::size_t v = 0; v < variants.size(); ++v) {
      const Samples& s = samples[v];
      const auto triple = [](const std::vector<double>& values, int width) {
        std::cout << std::setw(width) << Quantile(values, 0.5) << " " << std::setw(width) << Quantile(values, 0.95)
                  << " " << std::setw(width) << Quantile(values, 1.0);
      };
      std::cout << "  " << std::left << std::setw(22) << band.name << std::setw(22) << variants[v].name << std::right
                << std::setw(7) << s.frames << std::setw(8) << s.invalid << " | " << std::fixed << std::setprecision(2);
      triple(s.displacement_mm, 5);
      std::cout << " | ";
      triple(s.angle_deg, 5);
      std::cout << " | ";
      triple(s.position_mm, 6);
      std::cout << " | ";
      triple(s.rotation_deg, 5);
      std::cout << "\n";
    }
  }
}

}  // namespace

int RunTags(int argc, char** argv) {
  Arguments args;
  for (int i = 1; i < argc; ++i) {
    const bool has_value = i + 1 < argc;
    if (std::strcmp(argv[i], "--repeats") == 0 && has_value) {
      if (!ParseInt(argv[++i], 1, 100000, &args.repeats)) {
        std::cerr << "bopt-gmm-bench tags: --repeats needs an integer in [1, 100000]\n";
        return 2;
      }
    } else if (std::strcmp(argv[i], "--threads") == 0 && has_value) {
      if (!ParseInt(argv[++i], 1, 64, &args.threads)) {
        std::cerr << "bopt-gmm-bench tags: --threads needs an integer in [1, 64]\n";
        return 2;
      }
    } else if (std::strcmp(argv[i], "--tag-size") == 0 && has_value) {
      char* end = nullptr;
      args.tag_size = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end != '\0' || !(args.tag_size > 0.01 && args.tag_size < 0.5)) {
        std::cerr << "bopt-gmm-bench tags: --tag-size needs metres in (0.01, 0.5)\n";
        return 2;
      }
    } else if (std::strcmp(argv[i], "--quad-decimate") == 0 && has_value) {
      char* end = nullptr;
      args.quad_decimate = std::strtod(argv[++i], &end);
      if (end == argv[i] || *end != '\0' || !(args.quad_decimate >= 1.0 && args.quad_decimate <= 8.0)) {
        std::cerr << "bopt-gmm-bench tags: --quad-decimate needs a number in [1, 8]\n";
        return 2;
      }
    } else if (std::strcmp(argv[i], "--live") == 0) {
      args.live = true;
    } else if (std::strcmp(argv[i], "--scratch") == 0 && has_value) {
      args.scratch = argv[++i];
    } else if (std::strcmp(argv[i], "--no-accuracy") == 0) {
      args.accuracy = false;
    } else if (std::strcmp(argv[i], "--help") == 0 || std::strcmp(argv[i], "-h") == 0) {
      PrintHelp();
      return 0;
    } else {
      std::cerr << "bopt-gmm-bench tags: unknown or incomplete option '" << argv[i] << "'\n";
      PrintHelp();
      return 2;
    }
  }
  std::cout << "bopt-gmm-bench tags: hardware threads " << std::thread::hardware_concurrency() << "\n";
  if (args.live) return Live(args);
  TimeFrames(args);
  if (args.accuracy) Accuracy(args);
  return 0;
}

}  // namespace boptgmm::bench
