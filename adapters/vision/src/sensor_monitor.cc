// The monitor behind `bopt-gmm sense`: reads a camera frame by frame,
// measures each, and draws what the sensor saw for a person to check.

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "tag_measurer.h"
#include "vision_io.h"

namespace boptgmm {
namespace {

std::string Fixed(double value, int digits) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

cv::Point ToPoint(const Eigen::Vector2d& p) {
  return cv::Point(static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())));
}

// Text with a dark halo, readable on any background.
void Caption(cv::Mat* image, const std::string& text, cv::Point at, const cv::Scalar& colour, double scale) {
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(*image, text, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

}  // namespace

struct SensorMonitor::State {
  explicit State(const AprilTagSensorConfig& c) : config(c), source(OpenCameraSource(vision::CameraAtCalibratedSize(c.camera, c.intrinsics))), measurer(c) {}
  AprilTagSensorConfig config;
  std::unique_ptr<CameraSource> source;
  vision::TagMeasurer measurer;
  CameraFrame frame;
  FrameReport report;
  bool has_frame = false;

  // Projects points of a tag's frame (m) into the distorted image.
  std::vector<cv::Point2d> Project(const Eigen::Matrix3d& R_camera_tag, const Eigen::Vector3d& p_camera_tag,
                                   const std::vector<cv::Point3d>& points) const {
    cv::Mat R(3, 3, CV_64F);
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R.at<double>(r, c) = R_camera_tag(r, c);
    }
    cv::Mat rvec;
    cv::Rodrigues(R, rvec);
    const cv::Mat tvec = (cv::Mat_<double>(3, 1) << p_camera_tag.x(), p_camera_tag.y(), p_camera_tag.z());
    const CameraIntrinsics& k = config.intrinsics;
    const cv::Mat camera = (cv::Mat_<double>(3, 3) << k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
    std::vector<cv::Point2d> projected;
    cv::projectPoints(points, rvec, tvec, camera, cv::Mat(k.distortion, true), projected);
    return projected;
  }
};

SensorMonitor::SensorMonitor(const AprilTagSensorConfig& config) {
  std::string why;
  if (!config.IsValid(&why)) throw InvalidArgument("sensor monitor: invalid config: " + why);
  if (config.camera.uri.empty()) throw InvalidArgument("sensor monitor: camera.uri is empty (no camera to read)");
  state_ = std::make_unique<State>(config);
}

SensorMonitor::~SensorMonitor() = default;

bool SensorMonitor::Next(FrameReport* report) {
  if (!state_->source->Read(&state_->frame)) return false;
  state_->measurer.Measure(state_->frame, &state_->report);
  state_->has_frame = true;
  *report = state_->report;
  return true;
}

double SensorMonitor::Progress(const FrameReport& reference, const FrameReport& frame) const {
  return vision::ProgressBetween(state_->config, reference.R_static_moving, reference.p_static_moving,
                                 frame.R_static_moving, frame.p_static_moving);
}

void SensorMonitor::SaveAnnotated(const std::string& path, const FrameReport* reference) const {
  if (!state_->has_frame) throw InvalidArgument("SensorMonitor::SaveAnnotated('" + path + "'): no frame read yet");
  std::string extension = std::filesystem::path(path).extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension != ".png" && extension != ".jpg" && extension != ".jpeg") {
    throw SensorConfigError("annotated frame '" + path + "': the name must end in .png, .jpg or .jpeg");
  }
  const CameraFrame& frame = state_->frame;
  const FrameReport& report = state_->report;
  const AprilTagSensorConfig& config = state_->config;
  const cv::Mat gray(frame.height, frame.width, CV_8UC1, const_cast<std::uint8_t*>(frame.gray.data()));
  cv::Mat image;
  cv::cvtColor(gray, image, cv::COLOR_GRAY2BGR);
  const double scale = std::max(0.4, frame.height / 960.0);

  // Every detection: its outline (green for the configured tags, yellow
  // for others), its id, and the configured tags' axes (x red, y green, z
  // blue, half a tag long).
  for (const TagSighting& tag : report.tags) {
    const bool configured = tag.id == config.static_tag.id || tag.id == config.moving_tag.id;
    const cv::Scalar colour = configured ? cv::Scalar(0, 220, 0) : cv::Scalar(0, 220, 220);
    for (int i = 0; i < 4; ++i) {
      cv::line(image, ToPoint(tag.corners[static_cast<std::size_t>(i)]),
               ToPoint(tag.corners[static_cast<std::size_t>((i + 1) % 4)]), colour, 2, cv::LINE_AA);
    }
    Eigen::Vector2d centre = Eigen::Vector2d::Zero();
    for (const Eigen::Vector2d& corner : tag.corners) centre += corner / 4.0;
    Caption(&image, std::to_string(tag.id), ToPoint(centre), colour, scale);
    if (!tag.has_pose) continue;
    const double half = 0.5 * (tag.id == config.static_tag.id ? config.static_tag.size : config.moving_tag.size);
    const std::vector<cv::Point2d> axes =
        state_->Project(tag.R_camera_tag, tag.p_camera_tag, {{0, 0, 0}, {half, 0, 0}, {0, half, 0}, {0, 0, half}});
    const cv::Scalar colours[3] = {cv::Scalar(0, 0, 255), cv::Scalar(0, 255, 0), cv::Scalar(255, 0, 0)};
    for (int a = 0; a < 3; ++a) cv::line(image, axes[0], axes[static_cast<std::size_t>(a + 1)], colours[a], 2, cv::LINE_AA);
    // The measured axis, drawn from the static tag's centre (magenta).
    if (tag.id == config.static_tag.id) {
      const Eigen::Vector3d tip = config.axis * (2.0 * half);
      const std::vector<cv::Point2d> arrow =
          state_->Project(tag.R_camera_tag, tag.p_camera_tag, {{0, 0, 0}, {tip.x(), tip.y(), tip.z()}});
      cv::arrowedLine(image, arrow[0], arrow[1], cv::Scalar(255, 0, 255), 2, cv::LINE_AA, 0, 0.15);
    }
  }

  // The caption: what the sensor made of the frame.
  const bool rotation = config.measure == ProgressMeasure::kRotation;
  const std::string unit = rotation ? " rad" : " m";
  std::string line1 = "frame " + std::to_string(report.sequence) + "  t " + Fixed(report.time, 3) + " s  " +
                      std::to_string(report.tags.size()) + " tags  " + Fixed(report.detection_ms, 1) + " ms";
  std::string line2;
  if (report.problem == SensingProblem::kNone) {
    line2 = "coordinate " + Fixed(report.coordinate, 4) + unit;
    if (reference != nullptr && reference->problem == SensingProblem::kNone) {
      const double progress = Progress(*reference, report);
      line2 += "  progress " + Fixed(progress, 4) + unit;
      if (rotation) line2 += " (" + Fixed(progress * 180.0 / M_PI, 2) + " deg)";
    }
  } else {
    line2 = "problem: " + std::string(ToString(report.problem));
  }
  const int line_height = static_cast<int>(std::lround(30 * scale / 0.6));
  Caption(&image, line1, cv::Point(8, line_height), cv::Scalar(255, 255, 255), scale);
  Caption(&image, line2, cv::Point(8, 2 * line_height),
          report.problem == SensingProblem::kNone ? cv::Scalar(255, 255, 255) : cv::Scalar(80, 80, 255), scale);

  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(extension == ".png" ? ".png" : ".jpg", image, bytes)) {
    throw SensorConfigError("annotated frame '" + path + "': cannot encode the image");
  }
  try {
    WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
  } catch (const FileWriteError& e) {
    throw SensorConfigError(std::string("annotated frame: ") + e.what());
  }
}

std::string SensorMonitor::DescribeSource() const { return state_->source->Describe(); }

}  // namespace boptgmm
