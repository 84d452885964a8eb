// The MuJoCo scene camera: the tag layout against the models' geometry, the
// intrinsics against rendered pixels, determinism, threads, bad configs.
// EGL must start here: a machine without it fails these tests with the
// camera's message (CI installs libegl1, libegl-mesa0, libgl1-mesa-dri).

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>
#include <Eigen/Geometry>
#include <mujoco/mujoco.h>

#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/adapters/mujoco/scene_camera.h"
#include "boptgmm/application/episodes.h"

namespace boptgmm {
namespace {

// Test-side tag images (10 x 10 with a white border), not real tag36h11 codes.
// "Solid": the whole black square dark. "Marked": dark with one white cell
// at image row 2, column 2 (the top-left inner corner).
std::vector<std::uint8_t> SolidTag() {
  std::vector<std::uint8_t> image(100, 255);
  for (int r = 1; r < 9; ++r) {
    for (int c = 1; c < 9; ++c) image[static_cast<std::size_t>(r * 10 + c)] = 0;
  }
  return image;
}

std::vector<std::uint8_t> MarkedTag() {
  std::vector<std::uint8_t> image = SolidTag();
  image[2 * 10 + 2] = 255;
  return image;
}

MujocoSceneCameraConfig ConfigFor(const std::string& task) {
  MujocoSceneCameraConfig config;
  config.environment.task = DefaultTaskParameters(task);
  config.static_tag_image = SolidTag();
  config.moving_tag_image = MarkedTag();
  return config;
}

// The test's own view of a shipped model, to read geometry independently of
// the camera: tag and camera poses after mj_forward.
class ModelGeometry {
 public:
  explicit ModelGeometry(const std::string& task) {
    const std::string path = MujocoModelDirectory() + "/" + task + ".xml";
    char error[512] = "";
    model_ = mj_loadXML(path.c_str(), nullptr, error, sizeof error);
    INFO(error);
    REQUIRE(model_ != nullptr);
    data_ = mj_makeData(model_);
    object_qpos_ = model_->jnt_qposadr[mj_name2id(model_, mjOBJ_JOINT, "object_joint")];
    const int handle = mj_name2id(model_, mjOBJ_JOINT, "handle_joint");
    handle_qpos_ = handle >= 0 ? model_->jnt_qposadr[handle] : -1;
    for (int i = 0; i < 3; ++i) {
      const char* names[3] = {"ee_x", "ee_y", "ee_z"};
      ee_qpos_[static_cast<std::size_t>(i)] =
          model_->jnt_qposadr[mj_name2id(model_, mjOBJ_JOINT, names[i])];
    }
    static_tag_ = mj_name2id(model_, mjOBJ_GEOM, "static_tag");
    moving_tag_ = mj_name2id(model_, mjOBJ_GEOM, "moving_tag");
    camera_ = mj_name2id(model_, mjOBJ_CAMERA, "sensor_camera");
    REQUIRE(static_tag_ >= 0);
    REQUIRE(moving_tag_ >= 0);
    REQUIRE(camera_ >= 0);
  }
  ~ModelGeometry() {
    mj_deleteData(data_);
    mj_deleteModel(model_);
  }
  ModelGeometry(const ModelGeometry&) = delete;
  ModelGeometry& operator=(const ModelGeometry&) = delete;

  // The state an observation describes; the object frame from the
  // observation itself (the default tasks do not randomise yaw).
  void Set(const Observation& o) {
    const Eigen::Vector3d p_world_object = o.p_world_ee - o.p_object_ee;
    const int mocap = model_->body_mocapid[mj_name2id(model_, mjOBJ_BODY, "object")];
    for (int i = 0; i < 3; ++i) data_->mocap_pos[3 * mocap + i] = p_world_object(i);
    for (int i = 0; i < 3; ++i) data_->qpos[ee_qpos_[static_cast<std::size_t>(i)]] = o.p_world_ee(i);
    data_->qpos[object_qpos_] = o.object_joint;
    if (handle_qpos_ >= 0) data_->qpos[handle_qpos_] = o.auxiliary_joint;
    mj_forward(model_, data_);
  }

  // A tag's apriltag frame (x right, y down, z into the tag) in the world:
  // the geom's front (+z) face centre, axes (x, -y, -z) of the geom.
  Eigen::Isometry3d Tag(bool moving) const {
    const int geom = moving ? moving_tag_ : static_tag_;
    Eigen::Matrix3d R_world_geom;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_world_geom(r, c) = data_->geom_xmat[9 * geom + 3 * r + c];
    }
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = R_world_geom * Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
    X.translation() = Eigen::Vector3d(data_->geom_xpos + 3 * geom) +
                      R_world_geom.col(2) * model_->geom_size[3 * geom + 2];
    return X;
  }
  // The textured square's half edge (m).
  double HalfEdge(bool moving) const { return model_->geom_size[3 * (moving ? moving_tag_ : static_tag_)]; }
  int TagGeom(bool moving) const { return moving ? moving_tag_ : static_tag_; }

  // World point → pixel (OpenCV convention) through the given intrinsics
  // and the model camera's pose; false when behind the camera.
  bool Project(const CameraIntrinsics& k, const Eigen::Vector3d& p_world, Eigen::Vector2d* uv) const {
    Eigen::Matrix3d R_world_camera;
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) R_world_camera(r, c) = data_->cam_xmat[9 * camera_ + 3 * r + c];
    }
    const Eigen::Vector3d p_camera =
        R_world_camera.transpose() * (p_world - Eigen::Vector3d(data_->cam_xpos + 3 * camera_));
    // MuJoCo's camera looks along -z with y up; OpenCV's along +z with y down.
    const Eigen::Vector3d p_cv(p_camera.x(), -p_camera.y(), -p_camera.z());
    if (p_cv.z() <= 0.0) return false;
    *uv = Eigen::Vector2d(k.fx * p_cv.x() / p_cv.z() + k.cx, k.fy * p_cv.y() / p_cv.z() + k.cy);
    return true;
  }

  // True when a ray from the camera to `p_world` first meets geom `geom`.
  bool Visible(const Eigen::Vector3d& p_world, int geom) const {
    const Eigen::Vector3d from(data_->cam_xpos + 3 * camera_);
    const Eigen::Vector3d direction = p_world - from;
    int hit = -1;
    mj_ray(model_, data_, from.data(), direction.data(), nullptr, 1, -1, &hit);
    return hit == geom;
  }

 private:
  mjModel* model_ = nullptr;
  mjData* data_ = nullptr;
  int object_qpos_ = -1;
  int handle_qpos_ = -1;
  std::array<int, 3> ee_qpos_{};
  int static_tag_ = -1;
  int moving_tag_ = -1;
  int camera_ = -1;
};

// A point of a tag in its apriltag frame, in the world.
Eigen::Vector3d TagPoint(const Eigen::Isometry3d& X_world_tag, double x, double y) {
  return X_world_tag * Eigen::Vector3d(x, y, 0.0);
}

// The black square's corners in pixels.
std::array<Eigen::Vector2d, 4> BlackCorners(const ModelGeometry& g, const CameraIntrinsics& k,
                                            bool moving) {
  const Eigen::Isometry3d X = g.Tag(moving);
  const double h = 0.8 * g.HalfEdge(moving);
  std::array<Eigen::Vector2d, 4> corners;
  const double xs[4] = {-h, h, h, -h};
  const double ys[4] = {-h, -h, h, h};
  for (int i = 0; i < 4; ++i) {
    REQUIRE(g.Project(k, TagPoint(X, xs[i], ys[i]), &corners[static_cast<std::size_t>(i)]));
  }
  return corners;
}

// The image of a planar polygon's area centroid (shoelace formula).
Eigen::Vector2d PolygonCentroid(const std::array<Eigen::Vector2d, 4>& p) {
  double area = 0.0;
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d& a = p[i];
    const Eigen::Vector2d& b = p[(i + 1) % 4];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area += cross;
    c += (a + b) * cross;
  }
  return c / (3.0 * area);
}

// Is pixel (u, v) inside the convex quadrilateral q (either winding)?
bool Inside(const std::array<Eigen::Vector2d, 4>& q, double u, double v) {
  int sign = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const Eigen::Vector2d e = q[(i + 1) % 4] - q[i];
    const double cross = e.x() * (v - q[i].y()) - e.y() * (u - q[i].x());
    const int s = cross > 0 ? 1 : -1;
    if (sign == 0) sign = s;
    if (s != sign) return false;
  }
  return true;
}

std::uint8_t Pixel(const CameraFrame& f, const Eigen::Vector2d& uv) {
  const int u = static_cast<int>(std::lround(uv.x()));
  const int v = static_cast<int>(std::lround(uv.y()));
  REQUIRE((u >= 0 && u < f.width && v >= 0 && v < f.height));
  return f.gray[static_cast<std::size_t>(v) * f.width + u];
}

std::string ShippedModel(const std::string& task) {
  std::ifstream in(MujocoModelDirectory() + "/" + task + ".xml");
  REQUIRE(in.good());
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The MJCF text without every element that starts with one of `starts`
// (each an empty element ending in "/>").
std::string WithoutElements(std::string text, const std::vector<std::string>& starts) {
  for (const std::string& start : starts) {
    for (std::size_t at = text.find(start); at != std::string::npos; at = text.find(start, at)) {
      const std::size_t end = text.find("/>", at);
      REQUIRE(end != std::string::npos);
      text.erase(at, end + 2 - at);
    }
  }
  return text;
}

std::string WriteTemp(const std::string& name, const std::string& text) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() / name;
  std::ofstream(path) << text;
  return path.string();
}

// Observations of a scripted demonstration of `task` with seed `seed`.
std::vector<Observation> Demonstration(const std::string& task, std::uint64_t seed,
                                       bool end_on_success = true) {
  MujocoEnvironmentConfig config;
  config.task = DefaultTaskParameters(task);
  config.end_on_success = end_on_success;
  auto environment = MakeMujocoEnvironmentFactory(config)->Create();
  auto demonstrator = MakeScriptedDemonstrator(config.task);
  const EpisodeOutcome outcome =
      RunEpisode(*environment, *demonstrator, seed, {.record_trajectory = true});
  std::vector<Observation> observations;
  for (const auto& step : outcome.trajectory) observations.push_back(step.observation);
  return observations;
}

}  // namespace

TEST_CASE("Scene tag layouts match the models' geometry", "[adapters][mujoco][render]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    const SceneTagLayout layout = DefaultSceneTagLayout(task);
    ModelGeometry g(task);
    CHECK(layout.static_tag_id != layout.moving_tag_id);
    CHECK(layout.static_tag_size == Approx(0.8 * 2.0 * g.HalfEdge(false)).epsilon(1e-12));
    CHECK(layout.moving_tag_size == Approx(0.8 * 2.0 * g.HalfEdge(true)).epsilon(1e-12));
    CHECK(layout.axis_in_static_tag.norm() == Approx(1.0).epsilon(1e-12));
    CHECK(layout.rotation == (DefaultTaskParameters(task).progress_unit == "rad"));

    MujocoEnvironmentConfig environment;
    environment.task = DefaultTaskParameters(task);
    Observation o = MakeMujocoEnvironmentFactory(environment)->Create()->Reset(3);
    o.object_joint = 0.0;
    g.Set(o);
    const Eigen::Isometry3d X_static = g.Tag(false);
    const Eigen::Isometry3d X_ref = X_static.inverse() * g.Tag(true);
    for (double q : {0.05, 0.15, 0.3, 0.6}) {
      INFO("q = " << q);
      o.object_joint = q;
      g.Set(o);
      // The static tag stays; the moving one moves by q along the axis or
      // turns by q about it (opening positive).
      CHECK((g.Tag(false).matrix() - X_static.matrix()).norm() < 1e-12);
      const Eigen::Isometry3d X_now = g.Tag(false).inverse() * g.Tag(true);
      if (!layout.rotation) {
        const Eigen::Vector3d moved = X_now.translation() - X_ref.translation();
        CHECK((moved - q * layout.axis_in_static_tag).norm() < 1e-9);
        CHECK((X_now.linear() - X_ref.linear()).norm() < 1e-9);
      } else {
        const Eigen::Quaterniond turn(X_now.linear() * X_ref.linear().transpose());
        const double angle = 2.0 * std::atan2(turn.vec().dot(layout.axis_in_static_tag), turn.w());
        CHECK(angle == Approx(q).margin(1e-9));
        // The whole relative rotation is that twist: no other component.
        const Eigen::AngleAxisd expected(q, layout.axis_in_static_tag);
        CHECK((turn.toRotationMatrix() - expected.toRotationMatrix()).norm() < 1e-9);
      }
    }
  }
  CHECK_THROWS_WITH(DefaultSceneTagLayout("window"), Catch::Contains("hatch, drawer, door"));
}

TEST_CASE("Both tags are big and unoccluded in the camera over the tasks' ranges",
          "[adapters][mujoco][render]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    const MujocoTaskParameters p = DefaultTaskParameters(task);
    auto camera = MakeMujocoSceneCamera(ConfigFor(task));
    const CameraIntrinsics& k = camera->intrinsics();
    ModelGeometry g(task);
    // Object poses at the corners of the randomised ranges, the joint from
    // closed to past the threshold: both black squares are >= 40 px on
    // every side and inside the image.
    Observation o;
    for (double x : {p.object_x.low, p.object_x.high}) {
      for (double y : {p.object_y.low, p.object_y.high}) {
        for (double q : {0.0, p.success_threshold, 1.3 * p.success_threshold}) {
          INFO("object at " << x << ", " << y << ", joint " << q);
          o.p_object_ee = Eigen::Vector3d(-0.3, 0.0, 0.3);  // the finger out of the way
          o.p_world_ee = Eigen::Vector3d(x, y, p.object_z) + o.p_object_ee;
          o.object_joint = q;
          g.Set(o);
          for (bool moving : {false, true}) {
            const auto corners = BlackCorners(g, k, moving);
            for (std::size_t i = 0; i < 4; ++i) {
              CHECK((corners[i] - corners[(i + 1) % 4]).norm() >= 40.0);
              CHECK((corners[i].x() >= 0.0 && corners[i].x() <= k.width - 1.0));
              CHECK((corners[i].y() >= 0.0 && corners[i].y() <= k.height - 1.0));
            }
          }
        }
      }
    }
    // Along scripted demonstrations the end effector hides a tag's corners
    // or centre in few steps.
    int steps = 0;
    int hidden = 0;
    for (std::uint64_t seed : EpisodeSeeds(17, 6)) {
      for (const Observation& step : Demonstration(task, seed)) {
        g.Set(step);
        bool seen = true;
        for (bool moving : {false, true}) {
          const Eigen::Isometry3d X = g.Tag(moving);
          const double h = 0.8 * g.HalfEdge(moving);
          for (const auto& [x, y] : {std::pair{0.0, 0.0}, std::pair{-h, -h}, std::pair{h, -h},
                                     std::pair{h, h}, std::pair{-h, h}}) {
            seen = seen && g.Visible(TagPoint(X, 0.98 * x, 0.98 * y), g.TagGeom(moving));
          }
        }
        ++steps;
        hidden += seen ? 0 : 1;
      }
    }
    INFO(hidden << " of " << steps << " steps with a tag point hidden");
    CHECK(hidden <= steps / 50);
  }
}

TEST_CASE("The intrinsics project the scene onto the rendered pixels",
          "[adapters][mujoco][render]") {
  struct Case {
    std::string task;
    int width;
    int height;
    double fovy;
  };
  for (const Case& c : {Case{"hatch", 640, 480, 45.0}, Case{"drawer", 1280, 720, 45.0},
                        Case{"door", 800, 600, 60.0}, Case{"drawer", 640, 480, 40.0}}) {
    INFO(c.task << " " << c.width << "x" << c.height << " fovy " << c.fovy);
    MujocoSceneCameraConfig config = ConfigFor(c.task);
    config.width = c.width;
    config.height = c.height;
    config.fovy_degrees = c.fovy;
    config.pixel_noise = 0.0;
    auto camera = MakeMujocoSceneCamera(config);
    const CameraIntrinsics& k = camera->intrinsics();
    REQUIRE(k.IsValid(nullptr));
    CHECK(k.width == c.width);
    CHECK(k.height == c.height);
    CHECK(k.fx == Approx(0.5 * c.height / std::tan(0.5 * c.fovy * M_PI / 180.0)).epsilon(1e-12));
    CHECK(k.fy == k.fx);
    CHECK(k.distortion.empty());

    const std::vector<Observation> demo = Demonstration(c.task, 8);
    ModelGeometry g(c.task);
    for (const Observation& o : {demo.front(), demo[demo.size() / 2]}) {
      g.Set(o);
      CameraFrame frame;
      camera->Render(8, o, 0, &frame);
      REQUIRE(frame.width == c.width);
      REQUIRE(frame.height == c.height);
      REQUIRE(frame.gray.size() == static_cast<std::size_t>(c.width * c.height));

      // The static tag's black square: the centroid of its darkness inside
      // the middle of the white border is the image of its area centroid.
      const Eigen::Isometry3d X = g.Tag(false);
      const double h = g.HalfEdge(false);
      std::array<Eigen::Vector2d, 4> window;
      const double xs[4] = {-0.9 * h, 0.9 * h, 0.9 * h, -0.9 * h};
      const double ys[4] = {-0.9 * h, -0.9 * h, 0.9 * h, 0.9 * h};
      for (std::size_t i = 0; i < 4; ++i) {
        REQUIRE(g.Project(k, TagPoint(X, xs[i], ys[i]), &window[i]));
      }
      const Eigen::Vector2d white_uv = [&] {
        Eigen::Vector2d uv;
        REQUIRE(g.Project(k, TagPoint(X, 0.0, -0.9 * h), &uv));
        return uv;
      }();
      const double white = Pixel(frame, white_uv);
      REQUIRE(white > 150.0);
      double mass = 0.0;
      Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
      for (int v = 0; v < c.height; ++v) {
        for (int u = 0; u < c.width; ++u) {
          if (!Inside(window, u, v)) continue;
          const double dark =
              std::clamp((white - frame.gray[static_cast<std::size_t>(v) * c.width + u]) / white, 0.0, 1.0);
          mass += dark;
          centroid += dark * Eigen::Vector2d(u, v);
        }
      }
      REQUIRE(mass > 100.0);
      centroid /= mass;
      const Eigen::Vector2d expected = PolygonCentroid(BlackCorners(g, k, false));
      INFO("measured " << centroid.transpose() << ", projected " << expected.transpose());
      CHECK((centroid - expected).norm() < 0.5);
      CHECK((centroid - expected).norm() < 0.15);

      // The moving tag reads upright: its white cell (image row 2, column 2)
      // sits at the top-left of the apriltag frame (x right, y down), and
      // the mirrored cells are dark.
      const Eigen::Isometry3d M = g.Tag(true);
      const double cell = 0.2 * g.HalfEdge(true);
      const auto at = [&](int row, int column) {
        Eigen::Vector2d uv;
        REQUIRE(g.Project(k, TagPoint(M, (column + 0.5 - 5.0) * cell, (row + 0.5 - 5.0) * cell), &uv));
        return static_cast<int>(Pixel(frame, uv));
      };
      CHECK(at(2, 2) > 150);
      CHECK(at(2, 7) < 60);
      CHECK(at(7, 2) < 60);
      CHECK(at(7, 7) < 60);
      CHECK(at(0, 5) > 150);  // the white border
    }
  }
}

TEST_CASE("Rendering is deterministic and its noise follows seed and frame",
          "[adapters][mujoco][render]") {
  const std::vector<Observation> demo = Demonstration("drawer", 4);
  const Observation& o = demo[demo.size() / 2];
  auto camera = MakeMujocoSceneCamera(ConfigFor("drawer"));
  CameraFrame a;
  CameraFrame b;
  camera->Render(4, o, 2, &a);
  camera->Render(4, demo.front(), 0, &b);  // something else in between
  camera->Render(4, o, 2, &b);
  CHECK(a.gray == b.gray);
  CHECK(a.time.count() == o.time.count());
  CHECK(a.sequence == 2);

  // Another camera, another frame index, another seed.
  auto other = MakeMujocoSceneCamera(ConfigFor("drawer"));
  CameraFrame c;
  other->Render(4, o, 2, &c);
  CHECK(c.gray == a.gray);
  other->Render(4, o, 3, &c);
  CHECK(c.gray != a.gray);
  CHECK(c.sequence == 3);

  // The noise has the configured spread: a noise-free frame differs by
  // N(0, 2) per pixel away from clipping.
  MujocoSceneCameraConfig quiet_config = ConfigFor("drawer");
  quiet_config.pixel_noise = 0.0;
  auto quiet = MakeMujocoSceneCamera(quiet_config);
  CameraFrame clean;
  quiet->Render(4, o, 2, &clean);
  double sum = 0.0;
  double sum_sq = 0.0;
  int n = 0;
  for (std::size_t i = 0; i < clean.gray.size(); ++i) {
    if (clean.gray[i] < 20 || clean.gray[i] > 235) continue;
    const double d = static_cast<double>(a.gray[i]) - clean.gray[i];
    sum += d;
    sum_sq += d * d;
    ++n;
  }
  REQUIRE(n > 10000);
  CHECK(std::abs(sum / n) < 0.05);
  CHECK(std::sqrt(sum_sq / n) == Approx(std::sqrt(4.0 + 1.0 / 12.0)).epsilon(0.03));

  // A different seed places the object elsewhere.
  CameraFrame moved;
  quiet->Render(5, o, 2, &moved);
  CHECK(moved.gray != clean.gray);
}

TEST_CASE("Cameras render on other threads than their own, in parallel",
          "[adapters][mujoco][render]") {
  const std::vector<Observation> hatch = Demonstration("hatch", 9);
  const std::vector<Observation> door = Demonstration("door", 9);
  // Reference frames, one thread at a time.
  std::vector<CameraFrame> expected_hatch(4);
  std::vector<CameraFrame> expected_door(4);
  {
    auto h = MakeMujocoSceneCamera(ConfigFor("hatch"));
    auto d = MakeMujocoSceneCamera(ConfigFor("door"));
    for (int i = 0; i < 4; ++i) {
      h->Render(9, hatch[static_cast<std::size_t>(i) * hatch.size() / 4], i, &expected_hatch[static_cast<std::size_t>(i)]);
      d->Render(9, door[static_cast<std::size_t>(i) * door.size() / 4], i, &expected_door[static_cast<std::size_t>(i)]);
    }
  }
  // Made here, rendered on two threads at once.
  auto h = MakeMujocoSceneCamera(ConfigFor("hatch"));
  auto d = MakeMujocoSceneCamera(ConfigFor("door"));
  const auto run = [](SceneCamera* camera, const std::vector<Observation>* demo,
                      std::vector<CameraFrame>* frames) {
    for (int round = 0; round < 3; ++round) {
      for (int i = 0; i < 4; ++i) {
        camera->Render(9, (*demo)[static_cast<std::size_t>(i) * demo->size() / 4], i,
                       &(*frames)[static_cast<std::size_t>(round * 4 + i)]);
      }
    }
  };
  std::vector<CameraFrame> got_hatch(12);
  std::vector<CameraFrame> got_door(12);
  std::thread first(run, h.get(), &hatch, &got_hatch);
  std::thread second(run, d.get(), &door, &got_door);
  first.join();
  second.join();
  for (int i = 0; i < 12; ++i) {
    CHECK(got_hatch[static_cast<std::size_t>(i)].gray == expected_hatch[static_cast<std::size_t>(i % 4)].gray);
    CHECK(got_door[static_cast<std::size_t>(i)].gray == expected_door[static_cast<std::size_t>(i % 4)].gray);
  }
  // And back on this thread.
  CameraFrame again;
  h->Render(9, hatch[0], 0, &again);
  CHECK(again.gray == expected_hatch[0].gray);
}

TEST_CASE("Bad scene camera configurations are refused by name", "[adapters][mujoco][render]") {
  const auto refused = [](MujocoSceneCameraConfig config, const std::string& what) {
    std::string error;
    CHECK_FALSE(config.IsValid(&error));
    CHECK_THAT(error, Catch::Contains(what));
    CHECK_THROWS_AS(MakeMujocoSceneCamera(config), InvalidArgument);
  };
  MujocoSceneCameraConfig good = ConfigFor("hatch");
  CHECK(good.IsValid(nullptr));
  MujocoSceneCameraConfig bad = good;
  bad.static_tag_image.resize(99);
  refused(bad, "static_tag_image has 99 bytes");
  bad = good;
  bad.moving_tag_image.clear();
  refused(bad, "moving_tag_image has 0 bytes");
  bad = good;
  bad.width = 0;
  refused(bad, "image size 0x480");
  bad = good;
  bad.fovy_degrees = 180.0;
  refused(bad, "fovy_degrees");
  bad = good;
  bad.pixel_noise = -1.0;
  refused(bad, "pixel_noise");
  bad = good;
  bad.environment.controller.horizon = 0;
  refused(bad, "environment.controller: horizon");

  // A model without the camera: a SimulationModelError naming it.
  MujocoSceneCameraConfig no_camera = good;
  no_camera.environment.model_path =
      WriteTemp("scene_camera_no_camera.xml", WithoutElements(ShippedModel("hatch"), {"<camera "}));
  CHECK_THROWS_WITH(MakeMujocoSceneCamera(no_camera),
                    Catch::Contains("no camera named 'sensor_camera'"));
}

TEST_CASE("The tags, their mounts and the camera leave the dynamics bit-identical",
          "[adapters][mujoco][render]") {
  for (const std::string& task : MujocoTaskNames()) {
    INFO("task " << task);
    const std::string bare = WithoutElements(
        ShippedModel(task), {"<geom class=\"tag\"", "<geom class=\"mount\"", "<camera "});
    REQUIRE(bare.find("static_tag\" material") == std::string::npos);
    REQUIRE(bare.find("sensor_camera") == std::string::npos);
    MujocoEnvironmentConfig shipped;
    shipped.task = DefaultTaskParameters(task);
    MujocoEnvironmentConfig stripped = shipped;
    stripped.model_path = WriteTemp("scene_camera_bare_" + task + ".xml", bare);
    auto a = MakeMujocoEnvironmentFactory(shipped)->Create();
    auto b = MakeMujocoEnvironmentFactory(stripped)->Create();
    auto demonstrator = MakeScriptedDemonstrator(shipped.task);
    for (std::uint64_t seed : EpisodeSeeds(23, 3)) {
      const EpisodeOutcome x = RunEpisode(*a, *demonstrator, seed, {.record_trajectory = true});
      const EpisodeOutcome y = RunEpisode(*b, *demonstrator, seed, {.record_trajectory = true});
      REQUIRE(x.steps == y.steps);
      REQUIRE(x.reason == y.reason);
      for (std::size_t i = 0; i < x.trajectory.size(); ++i) {
        const Observation& p = x.trajectory[i].observation;
        const Observation& q = y.trajectory[i].observation;
        REQUIRE(p.p_world_ee == q.p_world_ee);
        REQUIRE(p.f_world_wrist == q.f_world_wrist);
        REQUIRE(p.tau_world_wrist == q.tau_world_wrist);
        REQUIRE(p.object_joint == q.object_joint);
        REQUIRE(p.object_joint_velocity == q.object_joint_velocity);
        REQUIRE(p.auxiliary_joint == q.auxiliary_joint);
      }
    }
  }
}

}  // namespace boptgmm
