#pragma once
/// @file
/// A fixed camera that renders the simulated tasks headless (EGL on Mesa's
/// surfaceless platform: no display, no GPU needed) with two AprilTags in
/// the scene: a static one on the task's frame (hatch frame, cabinet, door
/// frame) and a moving one on the part that moves (hatch panel, drawer
/// front, door leaf). MuJoCo and EGL stay private to the adapter.

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/ports/camera.h"

namespace boptgmm {

/// Where the tags are, for a sensor to be configured to match.
struct SceneTagLayout {
  /// tag36h11 ids and black-square edges (m).
  int static_tag_id = 0;
  double static_tag_size = 0.06;
  int moving_tag_id = 1;
  double moving_tag_size = 0.06;
  /// True for a hinge (progress = rotation, rad), false for a slide (m).
  bool rotation = false;
  /// The joint's axis in the static tag's frame (apriltag's convention:
  /// x right, y down, z into the tag), unit, signed so that opening is
  /// positive.
  Eigen::Vector3d axis_in_static_tag = Eigen::Vector3d::UnitX();
};

/// Configuration of a scene camera.
struct MujocoSceneCameraConfig {
  /// The task whose scene is drawn (the same parameters as the environment,
  /// so the object pose of an episode seed is the environment's).
  MujocoEnvironmentConfig environment;
  /// Image size (pixels) and vertical field of view (degrees).
  int width = 640;
  int height = 480;
  double fovy_degrees = 45.0;
  /// The 10 × 10 tag images (Tag36h11Image of the layout's ids).
  std::vector<std::uint8_t> static_tag_image;
  std::vector<std::uint8_t> moving_tag_image;
  /// Standard deviation of the Gaussian pixel noise added to every frame
  /// (grey levels, ≥ 0), seeded by the episode seed and frame index.
  double pixel_noise = 2.0;

  bool IsValid(std::string* error) const;
};

/// The tag layout of the shipped scene of `task_name` ("hatch", "drawer",
/// "door"). @throws InvalidArgument for an unknown name.
SceneTagLayout DefaultSceneTagLayout(std::string_view task_name);

/// Makes a camera with its own model copy and EGL context (made current on
/// the rendering thread at every Render, so it may be created on one thread
/// and used on another, one thread at a time).
/// @throws InvalidArgument for an invalid config; SimulationModelError when
///         the model cannot be loaded; ExternalError when EGL or OpenGL
///         cannot be initialised (the message says which call failed and
///         which packages provide it).
std::unique_ptr<SceneCamera> MakeMujocoSceneCamera(const MujocoSceneCameraConfig& config);

}  // namespace boptgmm
