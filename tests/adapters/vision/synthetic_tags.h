#pragma once
// Synthetic frames for the AprilTag tests and benchmarks: tag36h11 tags at
// known poses seen by a pinhole camera (with OpenCV's distortion model when
// the intrinsics carry one), rendered by inverse mapping each pixel's
// sub-samples onto the tag planes (area antialiasing), then occluders,
// Gaussian blur and Gaussian noise with a fixed seed.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/application/ports/camera.h"

namespace boptgmm::testing {

/// One tag in the scene: apriltag's tag frame (origin at the centre, x right,
/// y down, z into the tag) in the camera frame (x right, y down, z forward).
struct SyntheticTag {
  int id = 0;
  /// Edge of the black square (m).
  double size = 0.08;
  Eigen::Matrix3d R_camera_tag = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_camera_tag = Eigen::Vector3d(0.0, 0.0, 0.5);
};

/// A rectangle painted over the image before blur and noise (pixels,
/// [left, right) × [top, bottom)).
struct SyntheticOccluder {
  double left = 0.0;
  double top = 0.0;
  double right = 0.0;
  double bottom = 0.0;
  double value = 70.0;
};

struct SyntheticSceneOptions {
  CameraIntrinsics intrinsics;
  std::vector<SyntheticTag> tags;
  /// n × n sub-samples per pixel (≥ 1).
  int supersampling = 4;
  /// Grey levels of the printed tag's black and white.
  double black = 25.0;
  double white = 230.0;
  /// The background: a horizontal gradient between these levels.
  double background_left = 95.0;
  double background_right = 165.0;
  std::vector<SyntheticOccluder> occluders;
  /// Gaussian blur (pixels, 0 = none) and noise (grey levels, 0 = none).
  double blur_sigma = 0.0;
  double noise_sigma = 0.0;
  std::uint64_t seed = 1;
};

/// Renders the scene into *frame (width × height of the intrinsics).
void RenderSyntheticTags(const SyntheticSceneOptions& options, CameraFrame* frame);

/// Where a point of the camera frame appears in the image (pixels, OpenCV's
/// convention: the centre of pixel (c, r) is at (c, r)), with distortion.
Eigen::Vector2d ProjectToImage(const CameraIntrinsics& intrinsics, const Eigen::Vector3d& p_camera);

/// An occluder over the left `fraction` of the tag's black square as it
/// appears in the image (its bounding box, full height).
SyntheticOccluder OccluderOverTag(const CameraIntrinsics& intrinsics, const SyntheticTag& tag,
                                  double fraction);

/// The rotation of a tag that faces the camera (its z along the camera's z)
/// turned by `yaw` about the tag's y axis and then `pitch` about its x axis
/// (rad): the view angle between the tag's normal and the optical axis.
Eigen::Matrix3d TagFacingCamera(double yaw, double pitch);

/// One validation case: a static tag and a moving tag side by side, seen at
/// `distance` (m, the pair's centre on the optical axis) with the static tag
/// turned by `yaw` about its y axis and then `pitch` about its x axis (rad),
/// the moving tag at a reference pose and at a moved pose: displaced by
/// `motion` (m) along `axis` (displacement) or turned by `motion` (rad)
/// about `axis` through its edge next to the static tag (rotation), axis in the static tag's
/// frame. The moving tag turns towards the camera, so that neither tag is
/// seen at more than max(|yaw|, |pitch|) + its own tilt.
struct TagPairCase {
  double distance = 0.0;
  double yaw = 0.0;
  double pitch = 0.0;
  bool rotation = false;
  Eigen::Vector3d axis = Eigen::Vector3d::UnitX();
  double motion = 0.0;
  SyntheticTag static_tag;
  SyntheticTag moving_reference;
  SyntheticTag moving_moved;
};

/// The case with tags 0 (static) and 1 (moving) of edge `tag_size` (m):
/// displacement 0.03 m along (0.6, 0, −0.8) (out towards the camera and
/// sideways, as a drawer front opening), or a 25° turn about the hinge axis (0.25, 0.95, 0.2)/‖·‖, the
/// moving tag's reference pose turned 10° in its plane from the static one.
TagPairCase MakeTagPairCase(double distance, double yaw, double pitch, bool rotation, double tag_size);

/// The relative pose of the moving tag in the static tag's frame.
void RelativePose(const SyntheticTag& static_tag, const SyntheticTag& moving_tag, Eigen::Matrix3d* R_static_moving,
                  Eigen::Vector3d* p_static_moving);

}  // namespace boptgmm::testing
