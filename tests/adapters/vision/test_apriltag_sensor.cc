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
#include "drawn_tags.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"
#include "vision_io.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;
using testing::At;
using testing::kBeside;
using testing::LiveConfig;
using testing::RenderScene;
using testing::Scene;
using testing::SceneFactory;
using testing::ScriptedCamera;
using testing::StoreFrame;
using testing::TempDir;
using testing::TestConfig;
using testing::TestIntrinsics;
using testing::WriteFolder;

template <typename E>
std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception of the expected type)";
}

// ------------------------------------------------------------ scene sensor --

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

TEST_CASE("The scene sensor measures a rotation about the hinge axis in rad", "[adapters][vision]") {
  // The observation's joint turns the moving tag about its y axis.
  AprilTagSensorConfig config = TestConfig();
  config.measure = ProgressMeasure::kRotation;
  config.axis = Eigen::Vector3d::UnitY();
  config.success_threshold = 0.3;
  const auto factory = MakeAprilTagSceneSensorFactory(config, [] {
    return std::make_unique<ScriptedCamera>(
        [](const Observation& o, int, Scene* s) {
          s->displacement = 0.0;
          s->rotation = o.object_joint;
        },
        nullptr);
  });
  CHECK(factory->info().progress_unit == "rad");
  const auto sensor = factory->Create(0);
  REQUIRE(sensor->Start(2, At(0.05)).valid);
  const SuccessMeasurement end = sensor->Finish(At(0.05 + 0.35, 1.0));
  REQUIRE(end.valid);
  // Stated tolerance: 1°.
  CHECK(end.progress == Approx(0.35).margin(M_PI / 180.0));
  CHECK_THAT(sensor->Explain(end), Contains("rad") && Contains("deg"));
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

TEST_CASE("Start's reference is its median frame: outlier frames do not shift it", "[adapters][vision]") {
  // Start's first and last frames show the moving tag 2 and 3 cm off.
  const auto sensor = SceneFactory([](const Observation&, int index, Scene* s) {
                        if (index == 0) s->displacement += 0.02;
                        if (index == 4) s->displacement += 0.03;
                      })->Create(0);
  const SuccessMeasurement reference = sensor->Start(5, At(0.0));
  REQUIRE(reference.valid);
  CHECK(std::abs(reference.progress) < 1e-3);
  const SuccessMeasurement end = sensor->Finish(At(0.05, 1.0));
  REQUIRE(end.valid);
  CHECK(end.progress == Approx(0.05).margin(2e-3));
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
  CHECK_THAT(MessageOf<InvalidArgument>([&] { monitor.SaveAnnotated((dir / "a.png").string(), nullptr); }),
             Contains("no frame read yet"));
  FrameReport report;
  REQUIRE(monitor.Next(&report));
  CHECK(report.problem == SensingProblem::kNone);
  CHECK(report.tags.size() == 2);
  CHECK(report.coordinate == Approx(kBeside).margin(2e-3));
  const FrameReport reference = report;
  REQUIRE(monitor.Next(&report));
  CHECK(report.sequence == 1);
  CHECK(monitor.Progress(reference, report) == Approx(0.03).margin(2e-3));

  monitor.SaveAnnotated((dir / "annotated.png").string(), &reference);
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
  CHECK_THAT(MessageOf<SensorConfigError>([&] { monitor.SaveAnnotated((dir / "a.gif").string(), nullptr); }),
             Contains("a.gif"));
  CHECK_FALSE(monitor.Next(&report));

  SensorMonitor alone(LiveConfig("images:" + (dir / "lonely").string()));
  REQUIRE(alone.Next(&report));
  CHECK(report.problem == SensingProblem::kMovingTagNotSeen);
  CHECK(report.tags.size() == 1);
  alone.SaveAnnotated((dir / "lonely.jpg").string(), &report);
  CHECK(cv::imread((dir / "lonely.jpg").string()).cols == 640);
}

// A moving tag turned about 180° in its plane: its coordinate jumps between
// −π and π from frame to frame, its progress must not.
TEST_CASE("Rotations that straddle ±pi: Start's reference and the monitor's progress stay small",
          "[adapters][vision]") {
  TempDir dir;
  const auto write = [&](const std::string& folder, const std::vector<double>& degrees) {
    std::filesystem::create_directories(dir / folder);
    Scene scene;
    scene.noise = 2.0;
    for (std::size_t i = 0; i < degrees.size(); ++i) {
      scene.roll = degrees[i] * M_PI / 180.0;
      scene.seed = i + 1;
      char name[32];
      std::snprintf(name, sizeof name, "%04zu.png", i);
      cv::imwrite((dir / folder / name).string(), RenderScene(scene));
    }
  };
  AprilTagSensorConfig config = LiveConfig("");
  config.measure = ProgressMeasure::kRotation;
  config.axis = Eigen::Vector3d::UnitZ();
  config.success_threshold = 0.4;

  // Start's reference is the median frame by progress, not by the raw
  // coordinate: sorted by coordinate, 179° would be the median of these and
  // the same frames would measure +1° from it.
  write("still", {179.0, 181.0, 179.5, 180.5, 180.0});
  config.camera.uri = "images:" + (dir / "still").string();
  const auto sensor = MakeAprilTagSensorFactory(config)->Create(0);
  const SuccessMeasurement start = sensor->Start(1, At(0.0));
  REQUIRE(start.valid);
  CHECK(std::abs(start.progress) < 0.3 * M_PI / 180.0);
  const SuccessMeasurement end = sensor->Finish(At(0.0));
  REQUIRE(end.valid);
  CHECK(std::abs(end.progress) < 0.3 * M_PI / 180.0);

  write("turned", {178.0, 183.0});
  config.camera.uri = "images:" + (dir / "turned").string();
  SensorMonitor monitor(config);
  FrameReport first, second;
  REQUIRE(monitor.Next(&first));
  REQUIRE(monitor.Next(&second));
  REQUIRE(first.problem == SensingProblem::kNone);
  REQUIRE(second.problem == SensingProblem::kNone);
  CHECK(first.coordinate * second.coordinate < 0.0);  // the raw coordinates wrap
  CHECK(monitor.Progress(first, second) == Approx(5.0 * M_PI / 180.0).margin(0.3 * M_PI / 180.0));
  CHECK(monitor.Progress(second, first) == Approx(-5.0 * M_PI / 180.0).margin(0.3 * M_PI / 180.0));
}

}  // namespace

TEST_CASE("A V4L2 device without a size of its own is asked for the calibrated size", "[adapters][vision]") {
  const CameraIntrinsics k{
      .width = 1280, .height = 720, .fx = 900, .fy = 900, .cx = 640, .cy = 360, .distortion = {}};
  CameraSourceConfig device;
  device.uri = "v4l2:/dev/video0";
  const CameraSourceConfig asked = vision::CameraAtCalibratedSize(device, k);
  CHECK(asked.width == 1280);
  CHECK(asked.height == 720);
  CHECK(asked.uri == device.uri);
  // A size in the config stands (the device's readback check refuses it if
  // it differs from what the device delivers; the frames then do not match
  // the calibration and are named wrong_frame_size).
  device.width = 640;
  device.height = 480;
  CHECK(vision::CameraAtCalibratedSize(device, k).width == 640);
  // Recordings have their own size.
  CameraSourceConfig video;
  video.uri = "video:run.avi";
  CHECK(vision::CameraAtCalibratedSize(video, k).width == 0);
  CameraSourceConfig images;
  images.uri = "images:frames";
  CHECK(vision::CameraAtCalibratedSize(images, k).height == 0);
}

}  // namespace boptgmm
