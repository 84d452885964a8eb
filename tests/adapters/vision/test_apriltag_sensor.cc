// The AprilTag success sensors and the monitor, on frames drawn in the test:
// two tag36h11 tags (Tag36h11Image warped by each tag plane's homography)
// seen by a pinhole camera, the moving tag displaced along the static tag's
// x axis by a known amount. The scene sensor runs on a scripted SceneCamera;
// the live sensor on folders and video files of such frames.

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "adapters/temp_dir.h"
#include "allocation_counter.h"
#include "apriltag_sensor_internal.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;
using testing::TempDir;

template <typename E>
std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception of the expected type)";
}

CameraIntrinsics TestIntrinsics() {
  return CameraIntrinsics{.width = 640, .height = 480, .fx = 600.0, .fy = 600.0, .cx = 319.5, .cy = 239.5,
                          .distortion = {}};
}

// What the test camera shows.
struct Scene {
  // The moving tag's displacement along the static tag's x axis (m), from
  // 0.14 m beside it.
  double displacement = 0.0;
  bool show_static = true;
  bool show_moving = true;
  // A second copy of the static tag, below the first.
  bool duplicate_static = false;
  // Grey noise (levels, uniform ±) seeded by `seed`.
  double noise = 0.0;
  std::uint64_t seed = 1;
  // Image size (the calibrated 640×480 unless changed).
  int width = 640;
  int height = 480;
};

constexpr int kStaticId = 0;
constexpr int kMovingId = 1;
constexpr double kTagSize = 0.06;
constexpr double kBeside = 0.14;

// Warps tag `id` (black square of `size` m) with its frame at R, p in the
// camera frame onto *image (2× resolution, camera matrix `k2`).
void DrawTag(int id, double size, const cv::Matx33d& R, const cv::Vec3d& p, const cv::Matx33d& k2, cv::Mat* image) {
  const std::vector<std::uint8_t> pixels = Tag36h11Image(id);
  const cv::Mat small(10, 10, CV_8UC1, const_cast<std::uint8_t*>(pixels.data()));
  cv::Mat texture;
  const int t = 400;
  cv::resize(small, texture, cv::Size(t, t), 0, 0, cv::INTER_NEAREST);
  // Tag plane (x right, y down, in m; the whole printed tag is 10/8 of the
  // black square) → texture pixel centres.
  const double printed = size * 10.0 / 8.0;
  const cv::Matx33d plane_to_texture(t / printed, 0, t / 2.0 - 0.5, 0, t / printed, t / 2.0 - 0.5, 0, 0, 1);
  const cv::Matx33d plane_to_camera(R(0, 0), R(0, 1), p[0], R(1, 0), R(1, 1), p[1], R(2, 0), R(2, 1), p[2]);
  const cv::Matx33d H = k2 * plane_to_camera * plane_to_texture.inv();
  cv::warpPerspective(texture, *image, cv::Mat(H), image->size(), cv::INTER_LINEAR, cv::BORDER_TRANSPARENT);
}

// The static tag's pose: 0.6 m ahead, tilted 20° about x, a little left.
cv::Matx33d StaticRotation() {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(20.0 * CV_PI / 180.0, 10.0 * CV_PI / 180.0, 0.0), R);
  return R;
}
const cv::Vec3d kStaticPosition(-0.09, 0.0, 0.6);

// Renders `scene` as the camera with TestIntrinsics sees it (antialiased:
// drawn at twice the resolution and averaged down).
cv::Mat RenderScene(const Scene& scene) {
  const CameraIntrinsics k = TestIntrinsics();
  const double sx = static_cast<double>(scene.width) / k.width;
  const double sy = static_cast<double>(scene.height) / k.height;
  // Twice the resolution: x2 = 2x + 0.5 in pixel-centre coordinates.
  const cv::Matx33d k2(2 * k.fx * sx, 0, 2 * k.cx * sx + 0.5, 0, 2 * k.fy * sy, 2 * k.cy * sy + 0.5, 0, 0, 1);
  cv::Mat big(2 * scene.height, 2 * scene.width, CV_8UC1, cv::Scalar(110));
  const cv::Matx33d R = StaticRotation();
  if (scene.show_static) DrawTag(kStaticId, kTagSize, R, kStaticPosition, k2, &big);
  if (scene.duplicate_static) DrawTag(kStaticId, kTagSize, R, kStaticPosition + R * cv::Vec3d(0, 0.1, 0), k2, &big);
  if (scene.show_moving) {
    DrawTag(kMovingId, kTagSize, R, kStaticPosition + R * cv::Vec3d(kBeside + scene.displacement, 0, 0), k2, &big);
  }
  cv::Mat image;
  cv::resize(big, image, cv::Size(scene.width, scene.height), 0, 0, cv::INTER_AREA);
  if (scene.noise > 0.0) {
    std::mt19937_64 random(scene.seed);
    std::uniform_real_distribution<double> noise(-scene.noise, scene.noise);
    for (int r = 0; r < image.rows; ++r) {
      for (int c = 0; c < image.cols; ++c) {
        image.at<std::uint8_t>(r, c) = cv::saturate_cast<std::uint8_t>(image.at<std::uint8_t>(r, c) + noise(random));
      }
    }
  }
  return image;
}

void StoreFrame(const cv::Mat& image, CameraFrame* frame) {
  frame->width = image.cols;
  frame->height = image.rows;
  frame->gray.assign(image.datastart, image.dataend);
}

AprilTagSensorConfig TestConfig() {
  AprilTagSensorConfig config;
  config.intrinsics = TestIntrinsics();
  config.static_tag = TagSpec{kStaticId, kTagSize};
  config.moving_tag = TagSpec{kMovingId, kTagSize};
  config.measure = ProgressMeasure::kDisplacement;
  config.axis = Eigen::Vector3d::UnitX();
  config.success_threshold = 0.1;
  config.window = 5;
  config.grace_seconds = 5.0;
  config.sample_every_steps = 3;
  return config;
}

Observation At(double joint, double time = 0.0) {
  Observation observation;
  observation.object_joint = joint;
  observation.time = std::chrono::duration<double>(time);
  return observation;
}

// ------------------------------------------------------------ scene sensor --

// A SceneCamera that draws the test scene at the observation's object joint
// (the moving tag's displacement), noise seeded by episode seed and frame
// index; `script` may change the scene per frame. Records the frame indices.
class ScriptedCamera final : public SceneCamera {
 public:
  using Script = std::function<void(const Observation&, int frame_index, Scene*)>;
  explicit ScriptedCamera(Script script, std::vector<int>* indices) : script_(std::move(script)), indices_(indices) {}

 private:
  void DoRender(std::uint64_t episode_seed, const Observation& observation, int frame_index,
                CameraFrame* frame) override {
    Scene scene;
    scene.displacement = observation.object_joint;
    scene.noise = 3.0;
    scene.seed = episode_seed * 100003U + static_cast<std::uint64_t>(frame_index);
    if (script_) script_(observation, frame_index, &scene);
    if (indices_ != nullptr) indices_->push_back(frame_index);
    StoreFrame(RenderScene(scene), frame);
    frame->time = observation.time;
  }
  const CameraIntrinsics& DoIntrinsics() const override { return intrinsics_; }

  Script script_;
  std::vector<int>* indices_;
  CameraIntrinsics intrinsics_ = TestIntrinsics();
};

std::unique_ptr<SuccessSensorFactory> SceneFactory(ScriptedCamera::Script script = {},
                                                   std::vector<int>* indices = nullptr) {
  AprilTagSensorConfig config = TestConfig();
  config.intrinsics = CameraIntrinsics{};  // the camera's own replace them
  return MakeAprilTagSceneSensorFactory(
      config, [script, indices] { return std::make_unique<ScriptedCamera>(script, indices); });
}

TEST_CASE("The scene sensor measures the moving tag's displacement from Start's reference", "[adapters][vision]") {
  std::vector<int> indices;
  const auto factory = SceneFactory({}, &indices);
  CHECK(factory->info().name == "apriltag-sim");
  CHECK(factory->info().progress_unit == "m");
  CHECK(factory->info().success_threshold == 0.1);
  CHECK(factory->info().grace_period.count() == 5.0);
  CHECK(factory->info().sample_every_steps == 3);
  const auto sensor = factory->Create(0);

  CHECK_FALSE(sensor->Sample(At(0.0)).valid);  // before Start
  const double start = 0.02;
  const SuccessMeasurement reference = sensor->Start(7, At(start));
  REQUIRE(reference.valid);
  CHECK(reference.frames == 5);
  CHECK(std::abs(reference.progress) < 1e-3);
  CHECK(indices == std::vector<int>{0, 1, 2, 3, 4});

  // Samples use the last five frames, Start's included: the median moves
  // once three of them show the new position.
  const SuccessMeasurement first = sensor->Sample(At(start + 0.06, 0.1));
  REQUIRE(first.valid);
  CHECK(std::abs(first.progress) < 1e-3);
  CHECK(first.time == 0.1);
  sensor->Sample(At(start + 0.06, 0.2));
  const SuccessMeasurement third = sensor->Sample(At(start + 0.06, 0.3));
  REQUIRE(third.valid);
  CHECK(third.progress == Approx(0.06).margin(2e-3));
  CHECK(indices.back() == 7);

  const SuccessMeasurement end = sensor->Finish(At(start + 0.12, 2.0));
  REQUIRE(end.valid);
  CHECK(end.frames == 5);
  CHECK(end.progress == Approx(0.12).margin(2e-3));
  CHECK(end.time == 2.0);
  CHECK(indices == std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12});
  CHECK_THAT(sensor->Explain(end), Contains("progress 0.12") && Contains("5 frames"));
}

TEST_CASE("The scene sensor is deterministic: the same episode gives the same numbers", "[adapters][vision]") {
  const auto run = [] {
    const auto factory = SceneFactory();
    const auto sensor = factory->Create(0);
    std::vector<double> values;
    values.push_back(sensor->Start(11, At(0.0)).progress);
    for (int i = 1; i <= 6; ++i) values.push_back(sensor->Sample(At(0.015 * i, 0.1 * i)).progress);
    values.push_back(sensor->Finish(At(0.1, 1.0)).progress);
    return values;
  };
  const std::vector<double> a = run();
  const std::vector<double> b = run();
  CHECK(a == b);
  CHECK(a.back() == Approx(0.1).margin(2e-3));
}

TEST_CASE("The scene sensor never reports a success it cannot see", "[adapters][vision]") {
  const auto start_problem = [](ScriptedCamera::Script script) {
    const auto sensor = SceneFactory(std::move(script))->Create(0);
    const SuccessMeasurement m = sensor->Start(1, At(0.0));
    const SuccessMeasurement later = sensor->Sample(At(0.2, 0.1));
    const SuccessMeasurement end = sensor->Finish(At(0.2, 1.0));
    CHECK_FALSE(later.valid);
    CHECK_FALSE(end.valid);
    return std::make_pair(m, sensor->Explain(m));
  };
  SECTION("no tags") {
    const auto [m, why] = start_problem([](const Observation&, int, Scene* s) {
      s->show_static = false;
      s->show_moving = false;
    });
    CHECK_FALSE(m.valid);
    CHECK(m.problem == SensingProblem::kStaticTagNotSeen);
    CHECK_THAT(why, Contains("static tag 0 not seen"));
  }
  SECTION("only the static tag") {
    const auto [m, why] = start_problem([](const Observation&, int, Scene* s) { s->show_moving = false; });
    CHECK_FALSE(m.valid);
    CHECK(m.problem == SensingProblem::kMovingTagNotSeen);
    CHECK_THAT(why, Contains("moving tag 1 not seen"));
  }
  SECTION("only the moving tag") {
    const auto [m, why] = start_problem([](const Observation&, int, Scene* s) { s->show_static = false; });
    CHECK(m.problem == SensingProblem::kStaticTagNotSeen);
  }
  SECTION("the static tag twice") {
    const auto [m, why] = start_problem([](const Observation&, int, Scene* s) { s->duplicate_static = true; });
    CHECK_FALSE(m.valid);
    CHECK(m.problem == SensingProblem::kDuplicateTag);
    CHECK_THAT(why, Contains("more than once"));
  }
  SECTION("a frame of the wrong size") {
    const auto [m, why] = start_problem([](const Observation&, int, Scene* s) {
      s->width = 320;
      s->height = 240;
    });
    CHECK_FALSE(m.valid);
    CHECK(m.problem == SensingProblem::kWrongFrameSize);
    CHECK_THAT(why, Contains("640x480"));
  }
}

TEST_CASE("A tag hidden in one frame invalidates the samples whose window holds it", "[adapters][vision]") {
  // Frame 6 (the second sample) hides the moving tag.
  const auto sensor = SceneFactory([](const Observation&, int index, Scene* s) {
                        if (index == 6) s->show_moving = false;
                      })->Create(0);
  REQUIRE(sensor->Start(3, At(0.0)).valid);
  CHECK(sensor->Sample(At(0.05, 0.1)).valid);
  for (int i = 2; i <= 6; ++i) {
    const SuccessMeasurement m = sensor->Sample(At(0.05, 0.1 * i));
    INFO("sample " << i);
    CHECK_FALSE(m.valid);
    CHECK(m.problem == SensingProblem::kMovingTagNotSeen);
  }
  const SuccessMeasurement recovered = sensor->Sample(At(0.05, 0.7));
  REQUIRE(recovered.valid);
  CHECK(recovered.progress == Approx(0.05).margin(2e-3));
}

// A scene camera whose rendering fails from frame `fail_from` on.
class FailingCamera final : public SceneCamera {
 public:
  explicit FailingCamera(int fail_from) : fail_from_(fail_from) {}

 private:
  void DoRender(std::uint64_t, const Observation& observation, int frame_index, CameraFrame* frame) override {
    if (frame_index >= fail_from_) throw ExternalError("EGL context lost");
    StoreFrame(RenderScene(Scene{}), frame);
    frame->time = observation.time;
  }
  const CameraIntrinsics& DoIntrinsics() const override { return intrinsics_; }
  int fail_from_;
  CameraIntrinsics intrinsics_ = TestIntrinsics();
};

TEST_CASE("A scene camera that fails gives invalid samples and SensorUnavailable at Finish", "[adapters][vision]") {
  const auto factory =
      MakeAprilTagSceneSensorFactory(TestConfig(), [] { return std::make_unique<FailingCamera>(6); });
  const auto sensor = factory->Create(0);
  REQUIRE(sensor->Start(1, At(0.0)).valid);
  CHECK(sensor->Sample(At(0.0, 0.1)).valid);
  const SuccessMeasurement failed = sensor->Sample(At(0.0, 0.2));
  CHECK_FALSE(failed.valid);
  CHECK(failed.problem == SensingProblem::kNoFrame);
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { sensor->Finish(At(0.0, 1.0)); }), Contains("EGL context lost"));
}

TEST_CASE("The sensor factories refuse invalid configs", "[adapters][vision]") {
  AprilTagSensorConfig config = TestConfig();
  config.window = 0;
  CHECK_THAT(MessageOf<InvalidArgument>([&] { MakeAprilTagSceneSensorFactory(config, [] { return nullptr; }); }),
             Contains("window"));
  CHECK_THAT(MessageOf<InvalidArgument>([&] { MakeAprilTagSceneSensorFactory(TestConfig(), {}); }),
             Contains("no scene camera factory"));
  CHECK_THAT(MessageOf<InvalidArgument>([&] { MakeAprilTagSensorFactory(TestConfig()); }),
             Contains("camera.uri is empty"));
  AprilTagSensorConfig uncalibrated = TestConfig();
  uncalibrated.camera.uri = "images:/tmp";
  uncalibrated.intrinsics = CameraIntrinsics{};
  CHECK_THAT(MessageOf<InvalidArgument>([&] { MakeAprilTagSensorFactory(uncalibrated); }), Contains("intrinsics"));
}

// ------------------------------------------------------------- live sensor --

// Writes frames of `displacements` as PNGs 0000.png, 0001.png, … into dir.
void WriteFolder(const std::filesystem::path& dir, const std::vector<double>& displacements, Scene scene = {}) {
  std::filesystem::create_directories(dir);
  for (std::size_t i = 0; i < displacements.size(); ++i) {
    scene.displacement = displacements[i];
    scene.seed = i + 1;
    scene.noise = 2.0;
    char name[32];
    std::snprintf(name, sizeof name, "%04zu.png", i);
    cv::imwrite((dir / name).string(), RenderScene(scene));
  }
}

AprilTagSensorConfig LiveConfig(const std::string& uri) {
  AprilTagSensorConfig config = TestConfig();
  config.camera.uri = uri;
  config.detection_threads = 2;
  return config;
}

// Waits until the live sensor has measured its whole recording.
vision::LiveSensorCounts WaitForEnd(const SuccessSensor& sensor) {
  for (int i = 0; i < 6000; ++i) {
    const vision::LiveSensorCounts counts = vision::CountsOf(sensor);
    if (counts.source_ended && counts.measured + counts.dropped == counts.captured) return counts;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  FAIL("the recording did not end within 60 s");
  return {};
}

TEST_CASE("The live sensor replays a folder: Start's reference, then the known progress", "[adapters][vision]") {
  TempDir dir;
  std::vector<double> displacements(5, 0.0);
  displacements.resize(40, 0.08);
  WriteFolder(dir / "frames", displacements);
  const auto factory = MakeAprilTagSensorFactory(LiveConfig("images:" + (dir / "frames").string()));
  CHECK(factory->info().name == "apriltag");
  CHECK_THAT(MessageOf<InvalidArgument>([&] { factory->Create(1); }), Contains("cell 0 only"));
  const auto sensor = factory->Create(0);

  const SuccessMeasurement reference = sensor->Start(1, At(0.0));
  REQUIRE(reference.valid);
  CHECK(reference.frames == 5);
  CHECK(std::abs(reference.progress) < 1e-3);
  // Finish's frames come after the call, or are the recording's last: the
  // displaced tag either way.
  const SuccessMeasurement end = sensor->Finish(At(0.0));
  REQUIRE(end.valid);
  CHECK(end.progress == Approx(0.08).margin(2e-3));

  const vision::LiveSensorCounts counts = WaitForEnd(*sensor);
  CHECK(counts.captured == 40);
  CHECK(counts.measured == 40);
  CHECK(counts.dropped == 0);
  // An ended recording shows its last frames, and Sample allocates nothing.
  SuccessMeasurement sample;
  {
    testing::ScopedAllocationCount allocations;
    for (int i = 0; i < 100; ++i) sample = sensor->Sample(At(0.0));
    allocations.Stop();
    CHECK(allocations.count() == 0);
  }
  REQUIRE(sample.valid);
  CHECK(sample.frames == 5);
  CHECK(sample.progress == Approx(0.08).margin(2e-3));
}

TEST_CASE("The live sensor on frames of the wrong size or without the moving tag is invalid", "[adapters][vision]") {
  TempDir dir;
  Scene small;
  small.width = 320;
  small.height = 240;
  WriteFolder(dir / "small", std::vector<double>(8, 0.0), small);
  Scene lonely;
  lonely.show_moving = false;
  WriteFolder(dir / "lonely", std::vector<double>(8, 0.0), lonely);
  const auto small_sensor = MakeAprilTagSensorFactory(LiveConfig("images:" + (dir / "small").string()))->Create(0);
  const SuccessMeasurement wrong = small_sensor->Start(1, At(0.0));
  CHECK_FALSE(wrong.valid);
  CHECK(wrong.problem == SensingProblem::kWrongFrameSize);
  const auto lonely_sensor = MakeAprilTagSensorFactory(LiveConfig("images:" + (dir / "lonely").string()))->Create(0);
  const SuccessMeasurement unseen = lonely_sensor->Start(1, At(0.0));
  CHECK_FALSE(unseen.valid);
  CHECK(unseen.problem == SensingProblem::kMovingTagNotSeen);
  CHECK_FALSE(lonely_sensor->Finish(At(0.0)).valid);
}

TEST_CASE("The live sensor's camera that cannot be opened or fails is SensorUnavailable", "[adapters][vision]") {
  TempDir dir;
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { MakeAprilTagSensorFactory(LiveConfig("v4l2:/dev/video99"))->Create(0); }),
             Contains("/dev/video99"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] {
               MakeAprilTagSensorFactory(LiveConfig("video:" + (dir / "none.mp4").string()))->Create(0);
             }),
             Contains("none.mp4"));
  std::filesystem::create_directory(dir / "empty");
  CHECK_THAT(MessageOf<SensorUnavailable>([&] {
               MakeAprilTagSensorFactory(LiveConfig("images:" + (dir / "empty").string()))->Create(0);
             }),
             Contains("holds no"));

  // A file that cannot be decoded after 12 good frames: the next Start or
  // Finish after the capture thread met it throws, naming it.
  WriteFolder(dir / "broken", std::vector<double>(12, 0.0));
  testing::WriteText(dir / "broken" / "0012.png", "not a PNG");
  const auto sensor = MakeAprilTagSensorFactory(LiveConfig("images:" + (dir / "broken").string()))->Create(0);
  std::string message;
  for (int i = 0; i < 50 && message.empty(); ++i) {
    try {
      if (i == 0) {
        sensor->Start(1, At(0.0));
      } else {
        sensor->Finish(At(0.0));
      }
    } catch (const SensorUnavailable& e) {
      message = e.what();
    }
  }
  CHECK_THAT(message, Contains("0012.png") && Contains("cannot be decoded"));
  const SuccessMeasurement after = sensor->Sample(At(0.0));
  CHECK_FALSE(after.valid);
  CHECK(after.problem == SensingProblem::kStaleFrame);
  CHECK_THAT(sensor->Explain(after), Contains("the camera failed") && Contains("0012.png"));
}

TEST_CASE("A stalled paced recording makes samples stale", "[adapters][vision]") {
  TempDir dir;
  WriteFolder(dir / "slow", std::vector<double>(3, 0.0));
  AprilTagSensorConfig config = LiveConfig("images:" + (dir / "slow").string());
  config.camera.paced = true;
  config.camera.images_fps = 0.25;  // a frame every 4 s
  config.window = 1;
  config.max_frame_age_seconds = 0.2;
  const auto sensor = MakeAprilTagSensorFactory(config)->Create(0);
  REQUIRE(sensor->Start(1, At(0.0)).valid);
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  const SuccessMeasurement stale = sensor->Sample(At(0.0));
  CHECK_FALSE(stale.valid);
  CHECK(stale.problem == SensingProblem::kStaleFrame);
  CHECK_THAT(sensor->Explain(stale), Contains("older than 0.200 s"));
}

// Writes a 640×480 MJPEG video of `frames` frames at 30 fps, the moving tag
// sliding 0.1 m over it. False when this OpenCV cannot write one.
bool WriteVideo(const std::string& path, int frames) {
  cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, cv::Size(640, 480), true);
  if (!writer.isOpened()) return false;
  cv::Mat colour;
  for (int i = 0; i < frames; ++i) {
    Scene scene;
    scene.displacement = 0.1 * i / frames;
    cv::cvtColor(RenderScene(scene), colour, cv::COLOR_GRAY2BGR);
    writer.write(colour);
  }
  return true;
}

TEST_CASE("The live sensor keeps up with a 30 fps video (figures printed)", "[adapters][vision]") {
  TempDir dir;
  const std::string path = (dir / "run.avi").string();
  const int frames = 150;
  REQUIRE(WriteVideo(path, frames));
  for (const bool paced : {true, false}) {
    AprilTagSensorConfig config = LiveConfig("video:" + path);
    config.camera.paced = paced;
    const auto sensor = MakeAprilTagSensorFactory(config)->Create(0);
    const auto begin = std::chrono::steady_clock::now();
    REQUIRE(sensor->Start(1, At(0.0)).valid);
    const vision::LiveSensorCounts counts = WaitForEnd(*sensor);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    std::printf("live sensor, 640x480 MJPEG video, %s, 2 detection threads: captured %lld, measured %lld, "
                "dropped %lld in %.2f s (%.1f frames/s measured)\n",
                paced ? "paced at 30 fps" : "as fast as detection goes", static_cast<long long>(counts.captured),
                static_cast<long long>(counts.measured), static_cast<long long>(counts.dropped), seconds,
                counts.measured / seconds);
    CHECK(counts.captured == frames);
    CHECK(counts.measured + counts.dropped == frames);
    if (!paced) CHECK(counts.dropped == 0);
    const SuccessMeasurement end = sensor->Finish(At(0.0));
    REQUIRE(end.valid);
    // The reference is the median of frames 0–4, the end the last frames.
    CHECK(end.progress == Approx(0.1 * (frames - 3 - 2) / frames).margin(4e-3));
  }
}

// ----------------------------------------------------------------- monitor --

TEST_CASE("The monitor reports each frame and saves it annotated", "[adapters][vision]") {
  TempDir dir;
  WriteFolder(dir / "frames", {0.0, 0.03});
  Scene lonely;
  lonely.show_moving = false;
  WriteFolder(dir / "lonely", {0.0}, lonely);
  SensorMonitor monitor(LiveConfig("images:" + (dir / "frames").string()));
  CHECK_THAT(monitor.DescribeSource(), Contains("frames") && Contains("2 files"));
  CHECK_THAT(MessageOf<InvalidArgument>([&] { monitor.SaveAnnotated((dir / "a.png").string(), 0.0); }),
             Contains("no frame read yet"));
  FrameReport report;
  REQUIRE(monitor.Next(&report));
  CHECK(report.problem == SensingProblem::kNone);
  CHECK(report.tags.size() == 2);
  CHECK(report.coordinate == Approx(kBeside).margin(2e-3));
  const double reference = report.coordinate;
  REQUIRE(monitor.Next(&report));
  CHECK(report.sequence == 1);
  CHECK(report.coordinate - reference == Approx(0.03).margin(2e-3));

  monitor.SaveAnnotated((dir / "annotated.png").string(), reference);
  const cv::Mat saved = cv::imread((dir / "annotated.png").string(), cv::IMREAD_UNCHANGED);
  REQUIRE(saved.type() == CV_8UC3);
  CHECK(saved.cols == 640);
  CHECK(saved.rows == 480);
  // The outlines (green), the x axes (red) and the measured axis (magenta).
  const auto count = [&](const cv::Scalar& low, const cv::Scalar& high) {
    cv::Mat mask;
    cv::inRange(saved, low, high, mask);
    return cv::countNonZero(mask);
  };
  CHECK(count(cv::Scalar(0, 200, 0), cv::Scalar(40, 255, 40)) > 200);
  CHECK(count(cv::Scalar(0, 0, 200), cv::Scalar(40, 40, 255)) > 20);
  CHECK(count(cv::Scalar(200, 0, 200), cv::Scalar(255, 40, 255)) > 20);
  CHECK(testing::TemporaryFiles(dir.path()).empty());
  CHECK_THAT(MessageOf<SensorConfigError>([&] { monitor.SaveAnnotated((dir / "a.gif").string(), 0.0); }),
             Contains("a.gif"));
  CHECK_FALSE(monitor.Next(&report));

  SensorMonitor alone(LiveConfig("images:" + (dir / "lonely").string()));
  REQUIRE(alone.Next(&report));
  CHECK(report.problem == SensingProblem::kMovingTagNotSeen);
  CHECK(report.tags.size() == 1);
  alone.SaveAnnotated((dir / "lonely.jpg").string(), 0.0);
  CHECK(cv::imread((dir / "lonely.jpg").string()).cols == 640);
}

}  // namespace
}  // namespace boptgmm
