// The checks of the vision adapter's configuration structs: every field's
// range, and a message that names the field and its value.

#include <cmath>
#include <sstream>
#include <string>

#include "boptgmm/adapters/vision/apriltag_sensor.h"

namespace boptgmm {
namespace {

// tag36h11 has 587 codes (ids 0–586).
constexpr int kTag36h11Codes = 587;
// Bounds that catch typos before they allocate or wait: a window of 1000
// frames is half a minute of a 30 fps camera; an hour is longer than any
// episode; a sample every 10000 control steps is none in a 600-step episode.
constexpr int kMaxWindow = 1000;
constexpr double kMaxSeconds = 3600.0;
constexpr int kMaxSampleEvery = 10000;

std::string Precise(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

bool Fail(std::string* error, const std::string& why) {
  if (error != nullptr) *error = why;
  return false;
}

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

bool TagIsValid(const TagSpec& tag, const std::string& name, std::string* error) {
  if (tag.id < 0 || tag.id >= kTag36h11Codes) {
    return Fail(error, name + ".id must be a tag36h11 id in [0, " + std::to_string(kTag36h11Codes) +
                           "), got " + std::to_string(tag.id));
  }
  if (!(tag.size > 0.0) || !std::isfinite(tag.size)) {
    return Fail(error, name + ".size must be finite and > 0 m, got " + Precise(tag.size));
  }
  return true;
}

}  // namespace

bool CameraSourceConfig::IsValid(std::string* error) const {
  if (!uri.empty()) {
    bool known = false;
    for (const char* scheme : {"v4l2:", "video:", "images:"}) {
      if (StartsWith(uri, scheme)) {
        known = true;
        if (uri.size() == std::string(scheme).size()) {
          return Fail(error, "camera.uri '" + uri + "' names no device, file or folder after '" +
                                 scheme + "'");
        }
      }
    }
    if (!known) {
      return Fail(error, "camera.uri '" + uri +
                             "' must start with 'v4l2:', 'video:' or 'images:' (or be empty for a "
                             "scene camera)");
    }
  }
  if (width < 0 || height < 0 || (width == 0) != (height == 0)) {
    return Fail(error, "camera.width and camera.height must both be 0 (the device's default) or "
                       "both > 0, got " +
                           std::to_string(width) + "x" + std::to_string(height));
  }
  if (!(fps >= 0.0) || !std::isfinite(fps)) {
    return Fail(error, "camera.fps must be finite and >= 0, got " + Precise(fps));
  }
  if (!fourcc.empty() && fourcc != "MJPG" && fourcc != "YUYV") {
    return Fail(error, "camera.fourcc must be 'MJPG', 'YUYV' or empty, got '" + fourcc + "'");
  }
  if (!(images_fps > 0.0) || !std::isfinite(images_fps)) {
    return Fail(error, "camera.images_fps must be finite and > 0, got " + Precise(images_fps));
  }
  return true;
}

bool TagDetectorOptions::IsValid(std::string* error) const {
  if (!(quad_decimate >= 1.0) || !std::isfinite(quad_decimate)) {
    return Fail(error, "detector.quad_decimate must be finite and >= 1, got " + Precise(quad_decimate));
  }
  if (!(quad_sigma >= 0.0) || !std::isfinite(quad_sigma)) {
    return Fail(error, "detector.quad_sigma must be finite and >= 0, got " + Precise(quad_sigma));
  }
  if (max_hamming < 0 || max_hamming > 2) {
    return Fail(error, "detector.max_hamming must be 0, 1 or 2, got " + std::to_string(max_hamming));
  }
  if (!(min_decision_margin >= 0.0) || !std::isfinite(min_decision_margin)) {
    return Fail(error, "detector.min_decision_margin must be finite and >= 0, got " +
                           Precise(min_decision_margin));
  }
  return true;
}

std::string AprilTagSensorConfig::progress_unit() const {
  return measure == ProgressMeasure::kRotation ? "rad" : "m";
}

bool AprilTagSensorConfig::IsValid(std::string* error) const {
  if (!camera.IsValid(error)) return false;
  std::string why;
  if (!intrinsics.IsValid(&why)) return Fail(error, "intrinsics: " + why);
  if (!TagIsValid(static_tag, "static_tag", error)) return false;
  if (!TagIsValid(moving_tag, "moving_tag", error)) return false;
  if (static_tag.id == moving_tag.id) {
    return Fail(error, "static_tag.id and moving_tag.id must differ, both are " +
                           std::to_string(static_tag.id));
  }
  if (measure != ProgressMeasure::kDisplacement && measure != ProgressMeasure::kRotation) {
    return Fail(error, "measure must be displacement or rotation, got " +
                           std::to_string(static_cast<int>(measure)));
  }
  if (!axis.allFinite() || std::abs(axis.norm() - 1.0) > 1e-6) {
    std::ostringstream text;
    text.precision(17);
    text << "axis must be a finite unit vector, got (" << axis.x() << ", " << axis.y() << ", "
         << axis.z() << ") of norm " << axis.norm();
    return Fail(error, text.str());
  }
  // Progress counts from the episode's start towards the threshold; the
  // direction belongs in `axis`. A threshold <= 0 would call the closed scene
  // a success.
  if (!(success_threshold > 0.0) || !std::isfinite(success_threshold)) {
    return Fail(error, "success_threshold must be finite and > 0 (progress from the start; a "
                       "negative direction belongs in axis), got " +
                           Precise(success_threshold));
  }
  if (!(stop_margin >= 0.0) || !std::isfinite(stop_margin)) {
    return Fail(error, "stop_margin must be finite and >= 0, got " + Precise(stop_margin));
  }
  if (window < 1 || window > kMaxWindow) {
    return Fail(error, "window must be in [1, " + std::to_string(kMaxWindow) + "] frames, got " +
                           std::to_string(window));
  }
  // A live camera's Start and Finish wait up to grace_seconds for their
  // frames: 0 would never see one, and beyond an hour no lab waits.
  if (!(grace_seconds > 0.0) || !(grace_seconds <= kMaxSeconds)) {
    return Fail(error, "grace_seconds must be in (0, " + Precise(kMaxSeconds) + "] s, got " +
                           Precise(grace_seconds));
  }
  if (sample_every_steps < 1 || sample_every_steps > kMaxSampleEvery) {
    return Fail(error, "sample_every_steps must be in [1, " + std::to_string(kMaxSampleEvery) +
                           "], got " + std::to_string(sample_every_steps));
  }
  if (!(max_frame_age_seconds > 0.0) || !(max_frame_age_seconds <= kMaxSeconds)) {
    return Fail(error, "max_frame_age_seconds must be in (0, " + Precise(kMaxSeconds) + "] s, got " +
                           Precise(max_frame_age_seconds));
  }
  if (pose_method != PoseMethod::kAprilTag && pose_method != PoseMethod::kIppe) {
    return Fail(error, "pose_method must be apriltag or ippe, got " +
                           std::to_string(static_cast<int>(pose_method)));
  }
  if (!detector.IsValid(error)) return false;
  if (!(max_tag_distance > 0.0) || !std::isfinite(max_tag_distance)) {
    return Fail(error, "max_tag_distance must be finite and > 0 m, got " + Precise(max_tag_distance));
  }
  if (!(max_reprojection_error > 0.0) || !std::isfinite(max_reprojection_error)) {
    return Fail(error, "max_reprojection_error must be finite and > 0 px, got " +
                           Precise(max_reprojection_error));
  }
  if (detection_threads < 1 || detection_threads > 64) {
    return Fail(error, "detection_threads must be in [1, 64], got " + std::to_string(detection_threads));
  }
  return true;
}

}  // namespace boptgmm
