// TagMeasurer: one frame in, a FrameReport out — tag36h11 detection with a
// single-threaded apriltag detector, the pose of the configured tags from
// their undistorted corners, and the moving tag's pose in the static tag's
// frame with its plausibility.

#include "tag_measurer.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <numbers>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <apriltag/apriltag.h>
#include <apriltag/apriltag_pose.h>
#include <apriltag/common/image_u8.h>
#include <apriltag/common/matd.h>
#include <apriltag/common/zarray.h>
#include <apriltag/tag36h11.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "boptgmm/domain/errors.h"

namespace boptgmm::vision {
namespace {

// Smaller frames cannot hold a decodable tag; apriltag's tiling is not
// meant for them either.
constexpr int kMinimumDetectableSide = 16;

// The tag's corners in its own frame in apriltag's order (x right, y down,
// z into the tag), in units of half the tag size: also the order
// SOLVEPNP_IPPE_SQUARE expects.
constexpr std::array<std::array<double, 2>, 4> kUnitCorners{{{-1.0, 1.0}, {1.0, 1.0}, {1.0, -1.0}, {-1.0, -1.0}}};

// apriltag puts the centre of pixel (c, r) at (c + ½, r + ½); OpenCV, and
// so the calibrated intrinsics, at (c, r). Corners move to OpenCV's
// convention before anything else sees them (measured on rendered frames:
// apriltag's raw corners sit 0.50 px right of and below the true ones).
constexpr double kAprilTagPixelOffset = 0.5;

// The homography from the tag plane in half-size units (kUnitCorners) to
// `corners`, normalised so that H(2, 2) = 1; false when degenerate.
bool HomographyFromCorners(const std::vector<cv::Point2d>& corners, Eigen::Matrix3d* H) {
  Eigen::Matrix<double, 8, 8> A = Eigen::Matrix<double, 8, 8>::Zero();
  Eigen::Matrix<double, 8, 1> b;
  for (int i = 0; i < 4; ++i) {
    const double x = kUnitCorners[static_cast<std::size_t>(i)][0];
    const double y = kUnitCorners[static_cast<std::size_t>(i)][1];
    const double u = corners[static_cast<std::size_t>(i)].x;
    const double v = corners[static_cast<std::size_t>(i)].y;
    A.row(2 * i) << x, y, 1.0, 0.0, 0.0, 0.0, -u * x, -u * y;
    A.row(2 * i + 1) << 0.0, 0.0, 0.0, x, y, 1.0, -v * x, -v * y;
    b(2 * i) = u;
    b(2 * i + 1) = v;
  }
  const Eigen::FullPivLU<Eigen::Matrix<double, 8, 8>> lu(A);
  if (!lu.isInvertible()) return false;
  const Eigen::Matrix<double, 8, 1> h = lu.solve(b);
  if (!h.allFinite()) return false;
  *H << h(0), h(1), h(2), h(3), h(4), h(5), h(6), h(7), 1.0;
  return true;
}

// Bilinear grey level at (x, y) (OpenCV's pixel convention); NaN outside.
double Sample(const CameraFrame& frame, double x, double y) {
  if (!(x >= 0.0 && y >= 0.0 && x <= frame.width - 1.0 && y <= frame.height - 1.0)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const int x0 = std::min(static_cast<int>(x), frame.width - 2);
  const int y0 = std::min(static_cast<int>(y), frame.height - 2);
  const double fx = x - x0;
  const double fy = y - y0;
  const std::uint8_t* row = frame.gray.data() + static_cast<std::ptrdiff_t>(y0) * frame.width + x0;
  const double top = row[0] + fx * (row[1] - row[0]);
  const double bottom = row[frame.width] + fx * (row[frame.width + 1] - row[frame.width]);
  return top + fy * (bottom - top);
}

// Refines apriltag's corners (whose edge search steps in quarter pixels:
// 0.1–0.3 px off on rendered frames) to the intersections of lines fitted
// to sub-pixel edge points. Each edge point comes from a grey-level profile
// across the edge, from inside the black border to inside the white one:
// the area between the profile and the white level, over the white-to-black
// contrast, is the distance from the profile's start to the edge (exact for
// a pixel-integrated step, and unchanged by a symmetric blur). Keeps the
// corners when an edge is too short or too weak, or a refined corner moves
// more than a pixel.
void RefineCorners(const CameraFrame& frame, std::array<Eigen::Vector2d, 4>* corners) {
  constexpr double kStep = 0.5;            // along the normal (px)
  constexpr double kMinimumEdge = 10.0;    // px
  constexpr double kMinimumContrast = 20.0;  // grey levels
  constexpr int kMaxSamples = 16;
  const std::array<Eigen::Vector2d, 4>& c = *corners;
  const Eigen::Vector2d centre = 0.25 * (c[0] + c[1] + c[2] + c[3]);
  std::array<Eigen::Vector2d, 4> point_on_line;
  std::array<Eigen::Vector2d, 4> direction;
  for (int e = 0; e < 4; ++e) {
    const Eigen::Vector2d a = c[static_cast<std::size_t>(e)];
    const Eigen::Vector2d b = c[static_cast<std::size_t>((e + 1) % 4)];
    const double length = (b - a).norm();
    if (!(length >= kMinimumEdge)) return;
    const Eigen::Vector2d along = (b - a) / length;
    Eigen::Vector2d outward(-along.y(), along.x());
    if (outward.dot(0.5 * (a + b) - centre) < 0.0) outward = -outward;
    // The profile spans ±0.6 cells across the edge (the black border is one
    // of the square's 8 cells, the white border the next; farther in, the
    // data bits would bias it), at most ±4 px.
    const double cell = 2.0 * outward.dot(0.5 * (a + b) - centre) / 8.0;
    const double reach = std::clamp(0.6 * cell, 1.0, 4.0);
    const int samples = std::min(kMaxSamples, static_cast<int>(2.0 * reach / kStep));
    const double start = -0.5 * samples * kStep;
    const int points = std::clamp(static_cast<int>(length / 1.5), 8, 64);
    Eigen::Matrix<double, 64, 2> found;
    int n = 0;
    for (int i = 0; i < points; ++i) {
      const Eigen::Vector2d q = a + (0.12 + 0.76 * (i + 0.5) / points) * (b - a);
      std::array<double, kMaxSamples> profile{};
      bool inside = true;
      for (int k = 0; k < samples && inside; ++k) {
        const Eigen::Vector2d at = q + (start + (k + 0.5) * kStep) * outward;
        profile[static_cast<std::size_t>(k)] = Sample(frame, at.x(), at.y());
        inside = std::isfinite(profile[static_cast<std::size_t>(k)]);
      }
      if (!inside) continue;
      const double dark = 0.5 * (profile[0] + profile[1]);
      const double bright = 0.5 * (profile[static_cast<std::size_t>(samples - 1)] +
                                   profile[static_cast<std::size_t>(samples - 2)]);
      if (!(bright - dark >= kMinimumContrast)) continue;
      double darkness = 0.0;
      for (int k = 0; k < samples; ++k) darkness += (bright - profile[static_cast<std::size_t>(k)]) / (bright - dark);
      const double offset = start + kStep * darkness;
      if (!(std::abs(offset) <= 0.5 * samples * kStep)) continue;
      found.row(n++) = (q + offset * outward).transpose();
    }
    // A total-least-squares line, refitted without the points more than
    // 0.25 px (or three times the median residual) off it.
    Eigen::Vector2d mean = Eigen::Vector2d::Zero();
    Eigen::Vector2d line = along;
    for (int pass = 0; pass < 2; ++pass) {
      if (n < 6) return;
      mean = found.topRows(n).colwise().mean().transpose();
      Eigen::Matrix2d scatter = Eigen::Matrix2d::Zero();
      for (int i = 0; i < n; ++i) {
        const Eigen::Vector2d d = found.row(i).transpose() - mean;
        scatter += d * d.transpose();
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> solver(scatter);
      line = solver.eigenvectors().col(1);
      if (pass == 1) break;
      const Eigen::Vector2d normal(-line.y(), line.x());
      std::array<double, 64> residuals{};
      for (int i = 0; i < n; ++i) residuals[static_cast<std::size_t>(i)] = std::abs((found.row(i).transpose() - mean).dot(normal));
      std::array<double, 64> sorted = residuals;
      std::nth_element(sorted.begin(), sorted.begin() + n / 2, sorted.begin() + n);
      const double limit = std::max(0.25, 3.0 * sorted[static_cast<std::size_t>(n / 2)]);
      int kept = 0;
      for (int i = 0; i < n; ++i) {
        if (residuals[static_cast<std::size_t>(i)] <= limit) found.row(kept++) = found.row(i);
      }
      n = kept;
    }
    point_on_line[static_cast<std::size_t>(e)] = mean;
    direction[static_cast<std::size_t>(e)] = line;
  }
  std::array<Eigen::Vector2d, 4> refined;
  for (int i = 0; i < 4; ++i) {
    // Corner i joins edge i − 1 (from corner i − 1) and edge i.
    const std::size_t before = static_cast<std::size_t>((i + 3) % 4);
    const std::size_t after = static_cast<std::size_t>(i);
    Eigen::Matrix2d A;
    A.col(0) = direction[before];
    A.col(1) = -direction[after];
    if (std::abs(A.determinant()) < 1e-3) return;
    const Eigen::Vector2d st = A.inverse() * (point_on_line[after] - point_on_line[before]);
    refined[static_cast<std::size_t>(i)] = point_on_line[before] + st.x() * direction[before];
    if (!refined[static_cast<std::size_t>(i)].allFinite() ||
        (refined[static_cast<std::size_t>(i)] - c[static_cast<std::size_t>(i)]).norm() > 1.0) {
      return;
    }
  }
  *corners = refined;
}

double WrapAngle(double angle) {
  constexpr double kPi = std::numbers::pi;
  angle = std::remainder(angle, 2.0 * kPi);  // in [−π, π]
  return angle <= -kPi ? angle + 2.0 * kPi : angle;
}

// The signed twist angle about unit `axis` of R (swing-twist decomposition).
double TwistAngle(const Eigen::Matrix3d& R, const Eigen::Vector3d& axis) {
  const Eigen::Quaterniond q(R);
  return WrapAngle(2.0 * std::atan2(q.vec().dot(axis), q.w()));
}

}  // namespace

struct TagMeasurer::Detector {
  apriltag_family_t* family = nullptr;
  apriltag_detector_t* detector = nullptr;
  // estimate_tag_pose reads the detection's homography: rebuilt here from
  // the undistorted corners.
  matd_t* homography = nullptr;
  cv::Matx33d camera_matrix;
  std::vector<double> distortion;
  std::vector<cv::Point2d> corners_distorted = std::vector<cv::Point2d>(4);
  std::vector<cv::Point2d> corners_undistorted = std::vector<cv::Point2d>(4);
  std::vector<cv::Point2d> corners_projected = std::vector<cv::Point2d>(4);
  std::vector<cv::Point3d> object_points = std::vector<cv::Point3d>(4);

  // The pose of one detection of a tag of `tag_size` into *sighting; false
  // (has_pose = false) when the estimator gives none.
  bool EstimatePose(const AprilTagSensorConfig& config, const apriltag_detection_t& detection,
                    double tag_size, TagSighting* sighting);

  ~Detector() {
    std::free(homography);
    if (detector != nullptr) apriltag_detector_destroy(detector);
    if (family != nullptr) tag36h11_destroy(family);
  }
};

TagMeasurer::TagMeasurer(const AprilTagSensorConfig& config, bool refine_corners)
    : config_(config), refine_corners_(refine_corners) {
  std::string why;
  if (!config_.IsValid(&why)) throw InvalidArgument("TagMeasurer: invalid sensor configuration: " + why);
  detector_ = std::make_unique<Detector>();
  Detector& d = *detector_;
  d.family = tag36h11_create();
  d.detector = apriltag_detector_create();
  // apriltag 3.3's worker pool is not reliable: one thread per detector,
  // parallelism across frames.
  d.detector->nthreads = 1;
  d.detector->quad_decimate = static_cast<float>(config_.detector.quad_decimate);
  d.detector->quad_sigma = static_cast<float>(config_.detector.quad_sigma);
  d.detector->refine_edges = config_.detector.refine_edges;
  apriltag_detector_add_family_bits(d.detector, d.family, config_.detector.max_hamming);
  // libapriltag exports no matd functions: a matd_t is one allocation
  // (header + row-major data), made and freed here as the library does.
  d.homography = static_cast<matd_t*>(std::calloc(1, sizeof(matd_t) + 9 * sizeof(double)));
  if (d.homography == nullptr) throw std::bad_alloc();
  d.homography->nrows = 3;
  d.homography->ncols = 3;
  const CameraIntrinsics& k = config_.intrinsics;
  d.camera_matrix = cv::Matx33d(k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0);
  d.distortion = k.distortion;
}

TagMeasurer::~TagMeasurer() = default;

void TagMeasurer::Measure(const CameraFrame& frame, FrameReport* report) {
  const auto started = std::chrono::steady_clock::now();
  report->sequence = frame.sequence;
  report->time = frame.time.count();
  report->width = frame.width;
  report->height = frame.height;
  report->problem = SensingProblem::kNone;
  report->coordinate = 0.0;
  report->R_static_moving.setIdentity();
  report->p_static_moving.setZero();
  report->tags.clear();
  const auto finish = [&](SensingProblem problem) {
    report->problem = problem;
    report->detection_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - started).count();
  };

  const CameraIntrinsics& k = config_.intrinsics;
  if (frame.width != k.width || frame.height != k.height ||
      frame.gray.size() != static_cast<std::size_t>(k.width) * static_cast<std::size_t>(k.height)) {
    finish(SensingProblem::kWrongFrameSize);
    return;
  }
  if (frame.width < kMinimumDetectableSide || frame.height < kMinimumDetectableSide) {
    finish(SensingProblem::kStaticTagNotSeen);
    return;
  }

  Detector& d = *detector_;
  zarray_t* detections = nullptr;
  SensingProblem problem = SensingProblem::kNone;
  try {
    // The frame's rows are contiguous (stride = width): apriltag reads the
    // pixels in place and never writes to its input image.
    image_u8_t image{frame.width, frame.height, frame.width, const_cast<std::uint8_t*>(frame.gray.data())};
    detections = apriltag_detector_detect(d.detector, &image);
    int static_count = 0;
    int moving_count = 0;
    int static_index = -1;
    int moving_index = -1;
    const int n = detections == nullptr ? 0 : zarray_size(detections);
    for (int i = 0; i < n; ++i) {
      apriltag_detection_t* detection = nullptr;
      zarray_get(detections, i, &detection);
      if (detection->decision_margin < config_.detector.min_decision_margin) continue;
      TagSighting& sighting = report->tags.emplace_back();
      sighting.id = detection->id;
      for (int c = 0; c < 4; ++c) {
        sighting.corners[c] = Eigen::Vector2d(detection->p[c][0] - kAprilTagPixelOffset,
                                              detection->p[c][1] - kAprilTagPixelOffset);
      }
      if (refine_corners_) RefineCorners(frame, &sighting.corners);
      sighting.decision_margin = detection->decision_margin;
      sighting.hamming = detection->hamming;
      const bool is_static = detection->id == config_.static_tag.id;
      const bool is_moving = detection->id == config_.moving_tag.id;
      if (!is_static && !is_moving) continue;
      const int index = static_cast<int>(report->tags.size()) - 1;
      if (is_static) {
        ++static_count;
        static_index = index;
      } else {
        ++moving_count;
        moving_index = index;
      }
      d.EstimatePose(config_, *detection, is_static ? config_.static_tag.size : config_.moving_tag.size,
                   &sighting);
    }

    if (static_count > 1 || moving_count > 1) {
      problem = SensingProblem::kDuplicateTag;
    } else if (static_count == 0) {
      problem = SensingProblem::kStaticTagNotSeen;
    } else if (moving_count == 0) {
      problem = SensingProblem::kMovingTagNotSeen;
    } else {
      const TagSighting& s = report->tags[static_cast<std::size_t>(static_index)];
      const TagSighting& m = report->tags[static_cast<std::size_t>(moving_index)];
      const Eigen::Matrix3d R = s.R_camera_tag.transpose() * m.R_camera_tag;
      const Eigen::Vector3d p = s.R_camera_tag.transpose() * (m.p_camera_tag - s.p_camera_tag);
      const bool plausible = s.has_pose && m.has_pose && R.allFinite() && p.allFinite() &&
                             p.norm() <= config_.max_tag_distance &&
                             s.reprojection_error <= config_.max_reprojection_error &&
                             m.reprojection_error <= config_.max_reprojection_error;
      if (!plausible) {
        problem = SensingProblem::kImplausiblePose;
      } else {
        report->R_static_moving = R;
        report->p_static_moving = p;
        report->coordinate = ProgressCoordinate(config_, R, p);
        if (!std::isfinite(report->coordinate)) problem = SensingProblem::kImplausiblePose;
      }
    }
  } catch (...) {
    // OpenCV's cv::Exception or an exhausted heap: this frame cannot be
    // measured, the next one may be.
    problem = SensingProblem::kImplausiblePose;
  }
  if (detections != nullptr) apriltag_detections_destroy(detections);
  if (problem != SensingProblem::kNone) {
    report->R_static_moving.setIdentity();
    report->p_static_moving.setZero();
    report->coordinate = 0.0;
  }
  finish(problem);
}

bool TagMeasurer::Detector::EstimatePose(const AprilTagSensorConfig& config,
                                         const apriltag_detection_t& detection, double tag_size,
                                         TagSighting* sighting) {
  Detector& d = *this;
  sighting->has_pose = false;
  for (int c = 0; c < 4; ++c) d.corners_distorted[c] = cv::Point2d(sighting->corners[c].x(), sighting->corners[c].y());
  if (d.distortion.empty()) {
    d.corners_undistorted = d.corners_distorted;
  } else {
    // Back to pixels of the ideal pinhole camera (P = K); more iterations
    // than the default 5 so that strong distortion is inverted exactly.
    cv::undistortPoints(d.corners_distorted, d.corners_undistorted, d.camera_matrix, d.distortion,
                        cv::noArray(), d.camera_matrix,
                        cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 40, 1e-12));
  }
  const double half = tag_size / 2.0;
  for (int c = 0; c < 4; ++c) {
    d.object_points[c] = cv::Point3d(kUnitCorners[c][0] * half, kUnitCorners[c][1] * half, 0.0);
  }

  cv::Matx33d R;
  cv::Vec3d t;
  cv::Vec3d rvec;
  if (config.pose_method == PoseMethod::kIppe) {
    if (!cv::solvePnP(d.object_points, d.corners_undistorted, d.camera_matrix, cv::noArray(), rvec, t,
                      false, cv::SOLVEPNP_IPPE_SQUARE)) {
      return false;
    }
    cv::Rodrigues(rvec, R);
  } else {
    // The same detection with undistorted corners and their homography
    // (tag plane in half-size units → undistorted pixels).
    Eigen::Matrix3d H;
    if (!HomographyFromCorners(d.corners_undistorted, &H)) return false;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) MATD_EL(d.homography, r, c) = H(r, c);
    }
    apriltag_detection_t undistorted = detection;
    undistorted.H = d.homography;
    for (int c = 0; c < 4; ++c) {
      undistorted.p[c][0] = d.corners_undistorted[c].x;
      undistorted.p[c][1] = d.corners_undistorted[c].y;
    }
    undistorted.c[0] = H(0, 2) / H(2, 2);
    undistorted.c[1] = H(1, 2) / H(2, 2);
    const CameraIntrinsics& k = config.intrinsics;
    apriltag_detection_info_t info{&undistorted, tag_size, k.fx, k.fy, k.cx, k.cy};
    apriltag_pose_t pose{nullptr, nullptr};
    estimate_tag_pose(&info, &pose);
    // The results are single allocations (freed with free()).
    if (pose.R == nullptr || pose.t == nullptr) {
      std::free(pose.R);
      std::free(pose.t);
      return false;
    }
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R(r, c) = MATD_EL(pose.R, r, c);
      t[r] = MATD_EL(pose.t, r, 0);
    }
    std::free(pose.R);
    std::free(pose.t);
    cv::Rodrigues(R, rvec);
  }

  Eigen::Matrix3d R_camera_tag;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) R_camera_tag(r, c) = R(r, c);
  }
  const Eigen::Vector3d p_camera_tag(t[0], t[1], t[2]);
  // A tag behind the camera, or a degenerate solution, has no pose.
  if (!R_camera_tag.allFinite() || !p_camera_tag.allFinite() || !(p_camera_tag.z() > 0.0)) return false;

  // RMS corner reprojection error in the (distorted) image.
  cv::projectPoints(d.object_points, rvec, t, d.camera_matrix, d.distortion, d.corners_projected);
  double squared = 0.0;
  for (int c = 0; c < 4; ++c) {
    const cv::Point2d e = d.corners_projected[c] - d.corners_distorted[c];
    squared += e.dot(e);
  }
  sighting->R_camera_tag = R_camera_tag;
  sighting->p_camera_tag = p_camera_tag;
  sighting->reprojection_error = std::sqrt(squared / 4.0);
  sighting->has_pose = std::isfinite(sighting->reprojection_error);
  return sighting->has_pose;
}

double ProgressCoordinate(const AprilTagSensorConfig& config, const Eigen::Matrix3d& R_static_moving,
                          const Eigen::Vector3d& p_static_moving) {
  if (config.measure == ProgressMeasure::kRotation) return TwistAngle(R_static_moving, config.axis);
  return p_static_moving.dot(config.axis);
}

double ProgressBetween(const AprilTagSensorConfig& config, const Eigen::Matrix3d& R_reference,
                       const Eigen::Vector3d& p_reference, const Eigen::Matrix3d& R_now,
                       const Eigen::Vector3d& p_now) {
  if (config.measure == ProgressMeasure::kRotation) {
    return TwistAngle(R_now * R_reference.transpose(), config.axis);
  }
  return (p_now - p_reference).dot(config.axis);
}

}  // namespace boptgmm::vision
