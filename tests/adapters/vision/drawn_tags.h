#pragma once
// Frames for the AprilTag sensor tests, drawn with OpenCV: two tag36h11 tags
// (Tag36h11Image warped by each tag plane's homography) seen by a pinhole
// camera, the moving tag displaced along the static tag's x axis by a known
// amount; a scripted SceneCamera drawing them; folders of such frames.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/application/ports/camera.h"

namespace boptgmm::testing {

inline CameraIntrinsics TestIntrinsics() {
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
  // The moving tag's rotation about its own y axis (rad), the hinge.
  double rotation = 0.0;
  // Then its rotation in its own plane, about its z axis (rad).
  double roll = 0.0;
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
inline void DrawTag(int id, double size, const cv::Matx33d& R, const cv::Vec3d& p, const cv::Matx33d& k2, cv::Mat* image) {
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
inline cv::Matx33d StaticRotation() {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(20.0 * CV_PI / 180.0, 10.0 * CV_PI / 180.0, 0.0), R);
  return R;
}
inline const cv::Vec3d kStaticPosition(-0.09, 0.0, 0.6);

// Renders `scene` as the camera with TestIntrinsics sees it (antialiased:
// drawn at twice the resolution and averaged down).
inline cv::Mat RenderScene(const Scene& scene) {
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
    cv::Matx33d hinge;
    cv::Rodrigues(cv::Vec3d(0, scene.rotation, 0), hinge);
    cv::Matx33d roll;
    cv::Rodrigues(cv::Vec3d(0, 0, scene.roll), roll);
    DrawTag(kMovingId, kTagSize, R * hinge * roll, kStaticPosition + R * cv::Vec3d(kBeside + scene.displacement, 0, 0), k2,
            &big);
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

inline void StoreFrame(const cv::Mat& image, CameraFrame* frame) {
  frame->width = image.cols;
  frame->height = image.rows;
  frame->gray.assign(image.datastart, image.dataend);
}

inline AprilTagSensorConfig TestConfig() {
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

inline Observation At(double joint, double time = 0.0) {
  Observation observation;
  observation.object_joint = joint;
  observation.time = std::chrono::duration<double>(time);
  return observation;
}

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

inline std::unique_ptr<SuccessSensorFactory> SceneFactory(ScriptedCamera::Script script = {},
                                                   std::vector<int>* indices = nullptr) {
  AprilTagSensorConfig config = TestConfig();
  config.intrinsics = CameraIntrinsics{};  // the camera's own replace them
  return MakeAprilTagSceneSensorFactory(
      config, [script, indices] { return std::make_unique<ScriptedCamera>(script, indices); });
}

// Writes frames of `displacements` as PNGs 0000.png, 0001.png, … into dir.
inline void WriteFolder(const std::filesystem::path& dir, const std::vector<double>& displacements, Scene scene = {}) {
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

inline AprilTagSensorConfig LiveConfig(const std::string& uri) {
  AprilTagSensorConfig config = TestConfig();
  config.camera.uri = uri;
  config.detection_threads = 2;
  return config;
}

}  // namespace boptgmm::testing
