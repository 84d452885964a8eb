#include <cmath>
#include <sstream>
#include <string>

#include "boptgmm/application/ports/camera.h"
#include "boptgmm/application/ports/success_sensor.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

std::string Precise(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

}  // namespace

bool CameraIntrinsics::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (width <= 0 || height <= 0) {
    return fail("image size must be positive, got " + std::to_string(width) + "x" +
                std::to_string(height));
  }
  if (!(fx > 0.0) || !std::isfinite(fx)) return fail("fx must be finite and > 0, got " + Precise(fx));
  if (!(fy > 0.0) || !std::isfinite(fy)) return fail("fy must be finite and > 0, got " + Precise(fy));
  if (!(cx >= 0.0 && cx <= width) || !(cy >= 0.0 && cy <= height)) {
    return fail("principal point (" + Precise(cx) + ", " + Precise(cy) + ") lies outside the " +
                std::to_string(width) + "x" + std::to_string(height) + " image");
  }
  const std::size_t n = distortion.size();
  if (n != 0 && n != 4 && n != 5 && n != 8) {
    return fail("distortion needs 0, 4, 5 or 8 coefficients (k1 k2 p1 p2 [k3 [k4 k5 k6]]), got " +
                std::to_string(n));
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(distortion[i])) {
      return fail("distortion coefficient " + std::to_string(i) + " is " + Precise(distortion[i]));
    }
  }
  return true;
}

std::string_view ToString(SensingProblem problem) {
  switch (problem) {
    case SensingProblem::kNone: return "none";
    case SensingProblem::kNoFrame: return "no_frame";
    case SensingProblem::kStaleFrame: return "stale_frame";
    case SensingProblem::kStaticTagNotSeen: return "static_tag_not_seen";
    case SensingProblem::kMovingTagNotSeen: return "moving_tag_not_seen";
    case SensingProblem::kDuplicateTag: return "duplicate_tag";
    case SensingProblem::kImplausiblePose: return "implausible_pose";
    case SensingProblem::kWrongFrameSize: return "wrong_frame_size";
  }
  return "unknown";
}

bool SuccessSensorInfo::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (name.empty()) return fail("name is empty");
  if (progress_unit.empty()) return fail("progress_unit is empty");
  if (!std::isfinite(success_threshold)) {
    return fail("success_threshold must be finite, got " + Precise(success_threshold));
  }
  if (!(stop_margin >= 0.0) || !std::isfinite(stop_margin)) {
    return fail("stop_margin must be finite and >= 0, got " + Precise(stop_margin));
  }
  if (!(grace_period.count() >= 0.0) || !std::isfinite(grace_period.count())) {
    return fail("grace_period must be finite and >= 0 s, got " + Precise(grace_period.count()));
  }
  if (sample_every_steps < 1) {
    return fail("sample_every_steps must be >= 1, got " + std::to_string(sample_every_steps));
  }
  return true;
}

std::unique_ptr<SuccessSensor> SuccessSensorFactory::Create(int cell) const {
  if (cell < 0) throw InvalidArgument("SuccessSensorFactory::Create: cell = " + std::to_string(cell) + " < 0");
  std::string why;
  if (!info().IsValid(&why)) {
    throw InvalidArgument("success sensor '" + info().name + "': invalid SuccessSensorInfo: " + why);
  }
  std::unique_ptr<SuccessSensor> sensor = DoCreate(cell);
  if (!sensor) throw InvalidArgument("success sensor '" + info().name + "' made no sensor");
  return sensor;
}

}  // namespace boptgmm
