// The AprilTag sensor's per-frame core on synthetic frames rendered at known
// poses: accuracy over the working range, occlusion, the problem codes, and
// the progress arithmetic against analytic values.

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/Geometry>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/domain/errors.h"
#include "synthetic_tags.h"
#include "tag_measurer.h"

namespace boptgmm {
namespace {

using testing::SyntheticSceneOptions;
using testing::SyntheticTag;
using testing::TagPairCase;
using vision::TagMeasurer;

constexpr double kDegree = std::numbers::pi / 180.0;

// A webcam's 640×480 and 1280×720 modes (≈ 56° and 71° horizontal field).
CameraIntrinsics Vga() {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 600.0;
  k.fy = 600.0;
  k.cx = 319.5;
  k.cy = 239.5;
  return k;
}

CameraIntrinsics Hd() {
  CameraIntrinsics k;
  k.width = 1280;
  k.height = 720;
  k.fx = 900.0;
  k.fy = 900.0;
  k.cx = 639.5;
  k.cy = 359.5;
  return k;
}

AprilTagSensorConfig Config(const CameraIntrinsics& intrinsics, double tag_size, PoseMethod method) {
  AprilTagSensorConfig config;
  config.intrinsics = intrinsics;
  config.static_tag = {0, tag_size};
  config.moving_tag = {1, tag_size};
  config.pose_method = method;
  return config;
}

SyntheticSceneOptions Scene(const CameraIntrinsics& intrinsics, std::vector<SyntheticTag> tags, std::uint64_t seed) {
  SyntheticSceneOptions scene;
  scene.intrinsics = intrinsics;
  scene.tags = std::move(tags);
  // A slightly soft, noisy webcam image.
  scene.blur_sigma = 0.8;
  scene.noise_sigma = 2.0;
  scene.seed = seed;
  return scene;
}

CameraFrame Render(const SyntheticSceneOptions& scene) {
  CameraFrame frame;
  testing::RenderSyntheticTags(scene, &frame);
  return frame;
}

FrameReport MeasureWith(const AprilTagSensorConfig& config, const CameraFrame& frame) {
  TagMeasurer measurer(config);
  FrameReport report;
  measurer.Measure(frame, &report);
  return report;
}

// The band of the working range a camera mode covers, and the view angles
// (yaw, pitch of the static tag, degrees) sampled in it: up to ±60°.
struct Band {
  CameraIntrinsics intrinsics;
  std::vector<double> distances;
};

const std::vector<std::pair<double, double>>& ViewAngles() {
  static const std::vector<std::pair<double, double>> angles = {
      {0.0, 0.0}, {30.0, 0.0}, {-30.0, 0.0}, {60.0, 0.0}, {-60.0, 0.0}, {0.0, 40.0}, {0.0, -40.0}, {35.0, -35.0}};
  return angles;
}

struct Errors {
  double displacement = 0.0;  // m, worst
  double angle = 0.0;         // rad, worst
  int measured = 0;
};

double Median(std::vector<double> values) {
  std::sort(values.begin(), values.end());
  return values[values.size() / 2];
}

// What the sensor reports from `window` frames of the reference and of the
// moved scene (each frame with its own noise): the reference pose of the
// frame with the median coordinate, then the median of the progress from it.
double WindowProgress(const AprilTagSensorConfig& config, const std::vector<FrameReport>& reference,
                      const std::vector<FrameReport>& moved) {
  std::vector<double> coordinates;
  for (const FrameReport& r : reference) coordinates.push_back(r.coordinate);
  const double median = Median(coordinates);
  const FrameReport* chosen = &reference.front();
  for (const FrameReport& r : reference) {
    if (r.coordinate == median) chosen = &r;
  }
  std::vector<double> progress;
  for (const FrameReport& m : moved) {
    progress.push_back(vision::ProgressBetween(config, chosen->R_static_moving, chosen->p_static_moving,
                                               m.R_static_moving, m.p_static_moving));
  }
  return Median(progress);
}

// Measures `window` frames each of the reference, displaced and turned scene
// of every case of the band and returns the worst progress errors; every
// frame must be valid.
Errors WorstProgressErrors(const Band& band, double tag_size, PoseMethod method, int window,
                           const std::vector<double>& distortion = {}) {
  CameraIntrinsics intrinsics = band.intrinsics;
  intrinsics.distortion = distortion;
  Errors worst;
  std::uint64_t seed = 100;
  AprilTagSensorConfig shift_config = Config(intrinsics, tag_size, method);
  shift_config.measure = ProgressMeasure::kDisplacement;
  AprilTagSensorConfig turn_config = shift_config;
  turn_config.measure = ProgressMeasure::kRotation;
  TagMeasurer shift_measurer(shift_config);
  for (const double distance : band.distances) {
    for (const auto& [yaw, pitch] : ViewAngles()) {
      const TagPairCase shift = testing::MakeTagPairCase(distance, yaw * kDegree, pitch * kDegree, false, tag_size);
      const TagPairCase turn = testing::MakeTagPairCase(distance, yaw * kDegree, pitch * kDegree, true, tag_size);
      shift_config.axis = shift.axis;
      turn_config.axis = turn.axis;
      std::vector<FrameReport> at_reference(static_cast<std::size_t>(window));
      std::vector<FrameReport> at_shift(static_cast<std::size_t>(window));
      std::vector<FrameReport> at_turn(static_cast<std::size_t>(window));
      INFO("distance " << distance << " m, yaw " << yaw << "°, pitch " << pitch << "°");
      for (std::size_t k = 0; k < at_reference.size(); ++k) {
        shift_measurer.Measure(Render(Scene(intrinsics, {shift.static_tag, shift.moving_reference}, ++seed)),
                               &at_reference[k]);
        shift_measurer.Measure(Render(Scene(intrinsics, {shift.static_tag, shift.moving_moved}, ++seed)), &at_shift[k]);
        shift_measurer.Measure(Render(Scene(intrinsics, {turn.static_tag, turn.moving_moved}, ++seed)), &at_turn[k]);
        REQUIRE(at_reference[k].problem == SensingProblem::kNone);
        REQUIRE(at_shift[k].problem == SensingProblem::kNone);
        REQUIRE(at_turn[k].problem == SensingProblem::kNone);
      }
      // The coordinates the window's median is taken over.
      std::vector<FrameReport> turn_reference = at_reference;
      for (FrameReport& r : at_reference) r.coordinate = vision::ProgressCoordinate(shift_config, r.R_static_moving, r.p_static_moving);
      for (FrameReport& r : turn_reference) r.coordinate = vision::ProgressCoordinate(turn_config, r.R_static_moving, r.p_static_moving);
      const double displacement = WindowProgress(shift_config, at_reference, at_shift);
      const double angle = WindowProgress(turn_config, turn_reference, at_turn);
      worst.displacement = std::max(worst.displacement, std::abs(displacement - shift.motion));
      worst.angle = std::max(worst.angle, std::abs(angle - turn.motion));
      worst.measured += 3 * window;
    }
  }
  return worst;
}

constexpr double kTagSize = 0.08;  // black square (m): a 10 cm printed tag

// The working range, split by camera mode (one ctest each, so that
// each stays well within its timeout on a loaded machine). Three frames per
// measurement, fewer than the sensor's default window of 5.
constexpr int kWindow = 3;

void CheckBand(const Band& band) {
  const PoseMethod method = AprilTagSensorConfig{}.pose_method;
  const Errors worst = WorstProgressErrors(band, kTagSize, method, kWindow);
  INFO(band.intrinsics.width << "x" << band.intrinsics.height << ": worst displacement error "
                             << worst.displacement * 1e3 << " mm, angle error " << worst.angle / kDegree << "°");
  CHECK(worst.measured == 3 * kWindow * static_cast<int>(band.distances.size() * ViewAngles().size()));
  CHECK(worst.displacement <= 0.002);
  CHECK(worst.angle <= 0.5 * kDegree);
}

TEST_CASE("TagMeasurer measures displacement within 2 mm and rotation within 0.5 degrees at 0.3-0.9 m in 640x480",
          "[adapters][vision]") {
  CheckBand(Band{Vga(), {0.3, 0.6, 0.9}});
}

// An 8 cm tag is 32 px wide at 1.5 m in 640×480: too few for 2 mm.
TEST_CASE("TagMeasurer measures displacement within 2 mm and rotation within 0.5 degrees at 1.2-1.5 m in 1280x720",
          "[adapters][vision]") {
  CheckBand(Band{Hd(), {1.2, 1.5}});
}

TEST_CASE("TagMeasurer undistorts the corners of a camera with lens distortion", "[adapters][vision]") {
  // A wide webcam's barrel distortion (≈ 25 px at the image's corners).
  const std::vector<double> distortion = {-0.25, 0.1, 0.0005, -0.0004, 0.0};
  const Band band{Vga(), {0.5}};
  const Errors undistorted = WorstProgressErrors(band, kTagSize, PoseMethod::kIppe, 1, distortion);
  CHECK(undistorted.displacement <= 0.002);
  CHECK(undistorted.angle <= 0.5 * kDegree);

  // The same frames measured as if the lens had none are off: the check
  // above is sensitive to the undistortion.
  const TagPairCase shift = testing::MakeTagPairCase(0.5, 30.0 * kDegree, 0.0, false, kTagSize);
  CameraIntrinsics distorted = Vga();
  distorted.distortion = distortion;
  // Off-centre, where the lens bends most.
  SyntheticTag static_tag = shift.static_tag;
  SyntheticTag moving_tag = shift.moving_moved;
  static_tag.p_camera_tag += Eigen::Vector3d(0.12, 0.09, 0.0);
  moving_tag.p_camera_tag += Eigen::Vector3d(0.12, 0.09, 0.0);
  const CameraFrame frame = Render(Scene(distorted, {static_tag, moving_tag}, 7));
  const FrameReport with = MeasureWith(Config(distorted, kTagSize, PoseMethod::kIppe), frame);
  const FrameReport without = MeasureWith(Config(Vga(), kTagSize, PoseMethod::kIppe), frame);
  REQUIRE(with.problem == SensingProblem::kNone);
  Eigen::Matrix3d R_true;
  Eigen::Vector3d p_true;
  testing::RelativePose(static_tag, moving_tag, &R_true, &p_true);
  CHECK((with.p_static_moving - p_true).norm() < 0.002);
  CHECK((without.p_static_moving - p_true).norm() > 0.004);
}

TEST_CASE("TagMeasurer reports corners in OpenCV's pixel convention, refined to a small fraction of a pixel",
          "[adapters][vision]") {
  const AprilTagSensorConfig config = Config(Vga(), kTagSize, PoseMethod::kIppe);
  const TagPairCase c = testing::MakeTagPairCase(0.6, 25.0 * kDegree, -15.0 * kDegree, false, kTagSize);
  const CameraFrame frame = Render(Scene(Vga(), {c.static_tag, c.moving_reference}, 9));
  for (const bool refine : {true, false}) {
    TagMeasurer measurer(config, refine);
    FrameReport report;
    measurer.Measure(frame, &report);
    REQUIRE(report.tags.size() == 2);
    Eigen::Vector2d mean_offset = Eigen::Vector2d::Zero();
    double worst = 0.0;
    for (const TagSighting& sighting : report.tags) {
      const SyntheticTag& tag = sighting.id == 0 ? c.static_tag : c.moving_reference;
      const double h = tag.size / 2.0;
      // apriltag's order: (−h, h), (h, h), (h, −h), (−h, −h) in the tag frame.
      const double corners[4][2] = {{-h, h}, {h, h}, {h, -h}, {-h, -h}};
      for (int i = 0; i < 4; ++i) {
        const Eigen::Vector2d truth = testing::ProjectToImage(
            Vga(), tag.R_camera_tag * Eigen::Vector3d(corners[i][0], corners[i][1], 0.0) + tag.p_camera_tag);
        const Eigen::Vector2d offset = sighting.corners[static_cast<std::size_t>(i)] - truth;
        mean_offset += offset / 8.0;
        worst = std::max(worst, offset.norm());
      }
    }
    INFO((refine ? "refined" : "apriltag's") << " corners: mean offset " << mean_offset.transpose() << " px, worst "
                                             << worst << " px");
    // apriltag's own corners sit half a pixel right of and below OpenCV's
    // convention; the measurer takes that out.
    CHECK(mean_offset.norm() < 0.1);
    CHECK(worst < (refine ? 0.08 : 0.5));
  }
}

TEST_CASE("TagMeasurer never reports a wrong valid value for a partly occluded tag", "[adapters][vision]") {
  const AprilTagSensorConfig config = Config(Vga(), kTagSize, PoseMethod::kIppe);
  const TagPairCase c = testing::MakeTagPairCase(0.6, 20.0 * kDegree, 10.0 * kDegree, false, kTagSize);
  Eigen::Matrix3d R_true;
  Eigen::Vector3d p_true;
  testing::RelativePose(c.static_tag, c.moving_reference, &R_true, &p_true);
  int not_valid = 0;
  for (const bool occlude_static : {false, true}) {
    for (const double fraction : {0.03, 0.1, 0.25, 0.5, 0.8}) {
      SyntheticSceneOptions scene = Scene(Vga(), {c.static_tag, c.moving_reference}, 11);
      scene.occluders.push_back(
          testing::OccluderOverTag(Vga(), occlude_static ? c.static_tag : c.moving_reference, fraction));
      const FrameReport report = MeasureWith(config, Render(scene));
      INFO("occluded " << (occlude_static ? "static" : "moving") << " tag, fraction " << fraction);
      if (report.problem == SensingProblem::kNone) {
        CHECK((report.p_static_moving - p_true).norm() <= 0.002);
        CHECK(Eigen::AngleAxisd(report.R_static_moving * R_true.transpose()).angle() <= 0.5 * kDegree);
      } else {
        ++not_valid;
        CHECK((report.problem == (occlude_static ? SensingProblem::kStaticTagNotSeen : SensingProblem::kMovingTagNotSeen) ||
               report.problem == SensingProblem::kImplausiblePose));
      }
    }
  }
  // Half a tag covered hides it.
  CHECK(not_valid >= 4);
}

TEST_CASE("TagMeasurer reports each problem of a frame", "[adapters][vision]") {
  const AprilTagSensorConfig config = Config(Vga(), kTagSize, PoseMethod::kIppe);
  const TagPairCase c = testing::MakeTagPairCase(0.6, 20.0 * kDegree, 0.0, false, kTagSize);
  SyntheticTag other = c.moving_reference;
  other.id = 7;
  other.p_camera_tag += c.static_tag.R_camera_tag * Eigen::Vector3d(0.0, 0.12, 0.0);
  SyntheticTag second_static = c.static_tag;
  second_static.p_camera_tag += c.static_tag.R_camera_tag * Eigen::Vector3d(0.0, 0.12, 0.0);

  SECTION("both tags and a third: valid, the third reported without a pose") {
    CameraFrame frame = Render(Scene(Vga(), {c.static_tag, c.moving_reference, other}, 3));
    frame.sequence = 41;
    frame.time = std::chrono::duration<double>(2.5);
    const FrameReport report = MeasureWith(config, frame);
    CHECK(report.problem == SensingProblem::kNone);
    CHECK(report.sequence == 41);
    CHECK(report.time == 2.5);
    REQUIRE(report.tags.size() == 3);
    for (const TagSighting& tag : report.tags) {
      CHECK(tag.has_pose == (tag.id != 7));
      CHECK(tag.decision_margin >= config.detector.min_decision_margin);
      if (tag.has_pose) CHECK(tag.reprojection_error < 0.5);
    }
    // coordinate = p·axis (axis x by default).
    CHECK(report.coordinate == Approx(report.p_static_moving.x()).margin(1e-12));
    CHECK(report.detection_ms > 0.0);
  }
  SECTION("no tags") {
    const FrameReport report = MeasureWith(config, Render(Scene(Vga(), {}, 3)));
    CHECK(report.problem == SensingProblem::kStaticTagNotSeen);
    CHECK(report.tags.empty());
  }
  SECTION("only the static tag") {
    CHECK(MeasureWith(config, Render(Scene(Vga(), {c.static_tag, other}, 3))).problem ==
          SensingProblem::kMovingTagNotSeen);
  }
  SECTION("only the moving tag") {
    CHECK(MeasureWith(config, Render(Scene(Vga(), {c.moving_reference}, 3))).problem ==
          SensingProblem::kStaticTagNotSeen);
  }
  SECTION("the static id twice") {
    const FrameReport report = MeasureWith(config, Render(Scene(Vga(), {c.static_tag, second_static, c.moving_reference}, 3)));
    CHECK(report.problem == SensingProblem::kDuplicateTag);
    CHECK(report.tags.size() == 3);
  }
  SECTION("the moving id twice, static tag missing: the duplicate comes first") {
    SyntheticTag second_moving = c.moving_reference;
    second_moving.p_camera_tag += c.static_tag.R_camera_tag * Eigen::Vector3d(0.0, 0.12, 0.0);
    CHECK(MeasureWith(config, Render(Scene(Vga(), {c.moving_reference, second_moving}, 3))).problem ==
          SensingProblem::kDuplicateTag);
  }
  SECTION("a frame of another size, or with too few pixels") {
    const CameraFrame hd = Render(Scene(Hd(), {c.static_tag, c.moving_reference}, 3));
    CHECK(MeasureWith(config, hd).problem == SensingProblem::kWrongFrameSize);
    CameraFrame short_buffer = Render(Scene(Vga(), {c.static_tag, c.moving_reference}, 3));
    short_buffer.gray.resize(short_buffer.gray.size() - 1);
    CHECK(MeasureWith(config, short_buffer).problem == SensingProblem::kWrongFrameSize);
    CHECK(MeasureWith(config, CameraFrame{}).problem == SensingProblem::kWrongFrameSize);
  }
  SECTION("noise only") {
    SyntheticSceneOptions scene = Scene(Vga(), {}, 5);
    scene.noise_sigma = 60.0;
    const FrameReport report = MeasureWith(config, Render(scene));
    CHECK(report.problem == SensingProblem::kStaticTagNotSeen);
    CHECK(report.tags.empty());
  }
  SECTION("tags farther apart than max_tag_distance, or a reprojection error above the limit") {
    const CameraFrame frame = Render(Scene(Vga(), {c.static_tag, c.moving_reference}, 3));
    AprilTagSensorConfig close = config;
    close.max_tag_distance = 0.05;  // the tags are 0.12 m apart
    CHECK(MeasureWith(close, frame).problem == SensingProblem::kImplausiblePose);
    AprilTagSensorConfig strict = config;
    strict.max_reprojection_error = 1e-4;
    const FrameReport report = MeasureWith(strict, frame);
    CHECK(report.problem == SensingProblem::kImplausiblePose);
    CHECK(report.p_static_moving == Eigen::Vector3d::Zero());
  }
  SECTION("a decision margin above every detection's") {
    AprilTagSensorConfig picky = config;
    picky.detector.min_decision_margin = 1e6;
    const FrameReport report = MeasureWith(picky, Render(Scene(Vga(), {c.static_tag, c.moving_reference}, 3)));
    CHECK(report.problem == SensingProblem::kStaticTagNotSeen);
    CHECK(report.tags.empty());
  }
}

TEST_CASE("TagMeasurer reuses its report and measures the same frame the same way", "[adapters][vision]") {
  const AprilTagSensorConfig config = Config(Vga(), kTagSize, PoseMethod::kAprilTag);
  const TagPairCase c = testing::MakeTagPairCase(0.6, -30.0 * kDegree, 0.0, false, kTagSize);
  const CameraFrame frame = Render(Scene(Vga(), {c.static_tag, c.moving_reference}, 3));
  const CameraFrame empty = Render(Scene(Vga(), {}, 3));
  TagMeasurer measurer(config);
  FrameReport first, report;
  measurer.Measure(frame, &first);
  measurer.Measure(frame, &report);
  CHECK(report.p_static_moving == first.p_static_moving);
  measurer.Measure(empty, &report);
  CHECK(report.tags.empty());
  CHECK(report.problem == SensingProblem::kStaticTagNotSeen);
  CHECK(report.p_static_moving == Eigen::Vector3d::Zero());
  measurer.Measure(frame, &report);
  CHECK(report.problem == SensingProblem::kNone);
  CHECK(report.R_static_moving == first.R_static_moving);
}

TEST_CASE("TagMeasurer refuses an invalid configuration", "[adapters][vision]") {
  AprilTagSensorConfig config = Config(Vga(), kTagSize, PoseMethod::kIppe);
  config.moving_tag.id = 0;
  CHECK_THROWS_AS(TagMeasurer(config), InvalidArgument);
  CHECK_THROWS_WITH(TagMeasurer(config), Catch::Contains("moving_tag.id"));
}

TEST_CASE("Sensor configuration checks name the field and its value", "[adapters][vision]") {
  const AprilTagSensorConfig good = Config(Vga(), kTagSize, PoseMethod::kIppe);
  std::string why;
  REQUIRE(good.IsValid(&why));
  CHECK(good.progress_unit() == "m");
  const auto fails = [](const AprilTagSensorConfig& config, const std::string& field) {
    std::string error;
    const bool valid = config.IsValid(&error);
    INFO(error);
    CHECK_FALSE(valid);
    CHECK(error.find(field) != std::string::npos);
  };
  AprilTagSensorConfig c = good;
  c.intrinsics.fx = 0.0;
  fails(c, "intrinsics: fx");
  c = good;
  c.static_tag.id = 587;
  fails(c, "static_tag.id must be a tag36h11 id in [0, 587), got 587");
  c = good;
  c.moving_tag.size = -0.1;
  fails(c, "moving_tag.size");
  c = good;
  c.axis = Eigen::Vector3d(1.0, 1.0, 0.0);
  fails(c, "axis must be a finite unit vector");
  c = good;
  c.window = 0;
  fails(c, "window");
  c = good;
  c.window = 1001;
  fails(c, "window must be in [1, 1000]");
  c = good;
  c.grace_seconds = std::nan("");
  fails(c, "grace_seconds");
  c = good;
  c.grace_seconds = 0.0;
  fails(c, "grace_seconds");
  c = good;
  c.grace_seconds = 1e10;  // beyond the clock's nanoseconds: a deadline in the past
  fails(c, "grace_seconds");
  c = good;
  c.success_threshold = -0.18;
  fails(c, "success_threshold");
  c = good;
  c.success_threshold = 0.0;
  fails(c, "success_threshold");
  c = good;
  c.sample_every_steps = 10001;
  fails(c, "sample_every_steps");
  c = good;
  c.max_frame_age_seconds = 1e10;
  fails(c, "max_frame_age_seconds");
  c = good;
  c.sample_every_steps = 0;
  fails(c, "sample_every_steps");
  c = good;
  c.max_frame_age_seconds = 0.0;
  fails(c, "max_frame_age_seconds");
  c = good;
  c.max_tag_distance = 0.0;
  fails(c, "max_tag_distance");
  c = good;
  c.max_reprojection_error = INFINITY;
  fails(c, "max_reprojection_error");
  c = good;
  c.detection_threads = 0;
  fails(c, "detection_threads");
  c = good;
  c.success_threshold = NAN;
  fails(c, "success_threshold");
  c = good;
  c.detector.quad_decimate = 0.5;
  fails(c, "detector.quad_decimate");
  c = good;
  c.detector.quad_sigma = -1.0;
  fails(c, "detector.quad_sigma");
  c = good;
  c.detector.max_hamming = 3;
  fails(c, "detector.max_hamming");
  c = good;
  c.detector.min_decision_margin = -1.0;
  fails(c, "detector.min_decision_margin");
  c = good;
  c.camera.uri = "usb:0";
  fails(c, "camera.uri 'usb:0'");
  c = good;
  c.camera.uri = "video:";
  fails(c, "camera.uri 'video:'");
  c = good;
  c.camera.width = 640;
  fails(c, "camera.width and camera.height");
  c = good;
  c.camera.fourcc = "H264";
  fails(c, "camera.fourcc");
  c = good;
  c.camera.images_fps = 0.0;
  fails(c, "camera.images_fps");
  c = good;
  c.camera.fps = -1.0;
  fails(c, "camera.fps");
  c = good;
  c.measure = ProgressMeasure::kRotation;
  CHECK(c.progress_unit() == "rad");
  c.camera.uri = "images:frames";
  CHECK(c.IsValid(nullptr));
}

TEST_CASE("Tag36h11Image gives apriltag's printed pattern of an id", "[adapters][vision]") {
  const std::vector<std::uint8_t> tag = Tag36h11Image(0);
  REQUIRE(tag.size() == 100);
  for (int i = 0; i < 10; ++i) {
    // White border, then the black square's own border.
    CHECK(tag[static_cast<std::size_t>(i)] == 255);
    CHECK(tag[static_cast<std::size_t>(90 + i)] == 255);
    CHECK(tag[static_cast<std::size_t>(10 * i)] == 255);
    if (i >= 1 && i <= 8) {
      CHECK(tag[static_cast<std::size_t>(10 + i)] == 0);
      CHECK(tag[static_cast<std::size_t>(10 * i + 8)] == 0);
    }
  }
  CHECK(Tag36h11Image(1) != tag);
  CHECK(Tag36h11Image(586).size() == 100);
  CHECK_THROWS_AS(Tag36h11Image(587), InvalidArgument);
  CHECK_THROWS_WITH(Tag36h11Image(-1), Catch::Contains("id -1"));
}

// A rotation whose twist about `axis` is `twist` and whose swing (about an
// axis perpendicular to it) is `swing`.
Eigen::Matrix3d SwingTwist(const Eigen::Vector3d& axis, double twist, double swing) {
  const Eigen::Vector3d perpendicular = axis.unitOrthogonal();
  return (Eigen::AngleAxisd(swing, perpendicular) * Eigen::AngleAxisd(twist, axis)).toRotationMatrix();
}

TEST_CASE("ProgressBetween and ProgressCoordinate against analytic values", "[adapters][vision]") {
  AprilTagSensorConfig config = Config(Vga(), kTagSize, PoseMethod::kIppe);
  const Eigen::Matrix3d R_reference =
      Eigen::AngleAxisd(0.7, Eigen::Vector3d(1.0, -2.0, 0.5).normalized()).toRotationMatrix();
  const Eigen::Vector3d p_reference(0.12, -0.03, 0.04);

  SECTION("displacement along an oblique axis, whatever happens across it") {
    config.measure = ProgressMeasure::kDisplacement;
    config.axis = Eigen::Vector3d(0.6, 0.0, -0.8);
    const Eigen::Vector3d across = config.axis.unitOrthogonal();
    const Eigen::Vector3d p_now = p_reference + 0.2 * config.axis + 0.05 * across;
    CHECK(vision::ProgressBetween(config, R_reference, p_reference, R_reference * SwingTwist(config.axis, 0.3, 0.2), p_now) ==
          Approx(0.2).margin(1e-12));
    CHECK(vision::ProgressCoordinate(config, R_reference, p_now) ==
          Approx(p_reference.dot(config.axis) + 0.2).margin(1e-12));
  }
  SECTION("rotation about a hinge axis not aligned with the tag's axes") {
    config.measure = ProgressMeasure::kRotation;
    config.axis = Eigen::Vector3d(1.0, 2.0, 3.0).normalized();
    for (const double angle : {25.0, -25.0, 90.0, 170.0, -170.0, 179.9}) {
      for (const double swing : {0.0, 0.2, -0.4}) {
        INFO("twist " << angle << "°, swing " << swing << " rad");
        const Eigen::Matrix3d R_now = SwingTwist(config.axis, angle * kDegree, swing) * R_reference;
        CHECK(vision::ProgressBetween(config, R_reference, p_reference, R_now, p_reference + Eigen::Vector3d(0.3, 0, 0)) ==
              Approx(angle * kDegree).margin(1e-9));
        CHECK(vision::ProgressCoordinate(config, SwingTwist(config.axis, angle * kDegree, swing), p_reference) ==
              Approx(angle * kDegree).margin(1e-9));
      }
    }
    // Turned by 180°: +π, not −π.
    CHECK(vision::ProgressCoordinate(config, SwingTwist(config.axis, std::numbers::pi, 0.0), p_reference) ==
          Approx(std::numbers::pi).margin(1e-9));
    // A turn about the opposite axis is negative.
    AprilTagSensorConfig opposite = config;
    opposite.axis = -config.axis;
    CHECK(vision::ProgressCoordinate(opposite, SwingTwist(config.axis, 0.4, 0.1), p_reference) ==
          Approx(-0.4).margin(1e-9));
  }
}

}  // namespace
}  // namespace boptgmm
