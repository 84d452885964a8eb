#include "boptgmm/adapters/mujoco/scene_camera.h"

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <string>
#include <utility>

#include <mujoco/mujoco.h>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"
#include "mujoco_guard.h"
#include "mujoco_model.h"

namespace boptgmm {
namespace {

using mujoco_internal::GuardedCall;
using mujoco_internal::LastErrorMessage;
using mujoco_internal::LoadedModel;

constexpr int kTagPixels = 10;  // tag36h11 images are 10 x 10 with their white border
constexpr const char* kCameraName = "sensor_camera";
constexpr const char* kPackages =
    "headless rendering needs EGL with Mesa's surfaceless platform and an OpenGL driver "
    "(Debian packages libegl1, libegl-mesa0, libgl1-mesa-dri)";

std::string Hex(EGLint code) {
  char text[16];
  std::snprintf(text, sizeof text, "0x%04x", static_cast<unsigned>(code));
  return text;
}

[[noreturn]] void ThrowEgl(const std::string& call) {
  throw ExternalError("scene camera: " + call + " failed (EGL error " + Hex(eglGetError()) +
                      "); " + kPackages);
}

bool HasExtension(const char* extensions, const char* name) {
  if (extensions == nullptr) return false;
  const std::size_t length = std::strlen(name);
  for (const char* at = std::strstr(extensions, name); at != nullptr;
       at = std::strstr(at + length, name)) {
    const bool starts = at == extensions || at[-1] == ' ';
    const bool ends = at[length] == '\0' || at[length] == ' ';
    if (starts && ends) return true;
  }
  return false;
}

// One EGL display for the whole process, opened by the first camera and kept
// until the process ends: eglTerminate would end the contexts of every camera
// on it, and terminating it when the last camera goes unloads Mesa's driver,
// which leaks (LeakSanitizer: 240 bytes from llvmpipe and LLVM 15 per
// terminate, Mesa 22.3) and makes the next camera load it again.
class SharedDisplay {
 public:
  static EGLDisplay Acquire() {
    SharedDisplay& shared = Instance();
    std::lock_guard<std::mutex> lock(shared.mutex_);
    if (shared.display_ == EGL_NO_DISPLAY) shared.display_ = Open();
    return shared.display_;
  }

 private:
  static SharedDisplay& Instance() {
    static SharedDisplay shared;
    return shared;
  }

  static EGLDisplay Open() {
    const char* client = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!HasExtension(client, "EGL_EXT_platform_base") ||
        !HasExtension(client, "EGL_MESA_platform_surfaceless")) {
      throw ExternalError(
          std::string("scene camera: EGL lacks EGL_EXT_platform_base or "
                      "EGL_MESA_platform_surfaceless (client extensions: ") +
          (client != nullptr && client[0] != '\0' ? client : "none") + "); " + kPackages);
    }
    const auto get_platform_display = reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(
        eglGetProcAddress("eglGetPlatformDisplayEXT"));
    if (get_platform_display == nullptr) ThrowEgl("eglGetProcAddress(eglGetPlatformDisplayEXT)");
    EGLDisplay display =
        get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
    if (display == EGL_NO_DISPLAY) ThrowEgl("eglGetPlatformDisplayEXT(EGL_PLATFORM_SURFACELESS_MESA)");
    EGLint major = 0;
    EGLint minor = 0;
    if (eglInitialize(display, &major, &minor) != EGL_TRUE) ThrowEgl("eglInitialize");
    if (!HasExtension(eglQueryString(display, EGL_EXTENSIONS), "EGL_KHR_surfaceless_context")) {
      eglTerminate(display);
      throw ExternalError("scene camera: the EGL display lacks EGL_KHR_surfaceless_context; " +
                          std::string(kPackages));
    }
    return display;
  }

  std::mutex mutex_;
  EGLDisplay display_ = EGL_NO_DISPLAY;
};

// Arguments of the guarded renderer calls (MuJoCo's C functions report
// errors through mju_error, which the guard turns into a false return).
struct RenderCall {
  const mjModel* model = nullptr;
  mjData* data = nullptr;
  const mjvOption* option = nullptr;
  mjvCamera* camera = nullptr;
  mjvScene* scene = nullptr;
  mjrContext* context = nullptr;
  mjrRect viewport{0, 0, 0, 0};
  unsigned char* rgb = nullptr;
};

void DrawScene(void* argument) {
  auto* call = static_cast<RenderCall*>(argument);
  mj_forward(call->model, call->data);
  mjv_updateScene(call->model, call->data, call->option, nullptr, call->camera, mjCAT_ALL,
                  call->scene);
  mjr_setBuffer(mjFB_OFFSCREEN, call->context);
  mjr_render(call->viewport, call->scene, call->context);
  mjr_readPixels(call->rgb, nullptr, call->viewport, call->context);
}

void MakeContext(void* argument) {
  auto* call = static_cast<RenderCall*>(argument);
  mjr_makeContext(call->model, call->context, mjFONTSCALE_100);
  mjr_setBuffer(mjFB_OFFSCREEN, call->context);
}

void FreeContext(void* argument) { mjr_freeContext(static_cast<RenderCall*>(argument)->context); }

int RequireName(const mjModel* model, const std::string& path, int type, const char* name,
                const char* what) {
  const int id = mj_name2id(model, type, name);
  if (id < 0) {
    throw SimulationModelError("MuJoCo model '" + path + "' has no " + what + " named '" + name +
                               "' (the scene camera needs it)");
  }
  return id;
}

// Writes a 10 x 10 grey tag image into a 2D texture, each image pixel a
// block of texels (nearest neighbour). Texture row 0 shows at the geom's +y
// edge and column 0 at its -x edge, so the image reads upright on the geom's
// +z face.
void PaintTag(mjModel* model, const std::string& path, const char* name,
              const std::vector<std::uint8_t>& image) {
  const int texture = RequireName(model, path, mjOBJ_TEXTURE, name, "texture");
  const int width = model->tex_width[texture];
  const int height = model->tex_height[texture];
  if (model->tex_type[texture] != mjTEXTURE_2D || width % kTagPixels != 0 ||
      height % kTagPixels != 0) {
    throw SimulationModelError("MuJoCo model '" + path + "': texture '" + name +
                               "' must be 2d with a size a multiple of 10 texels, got " +
                               std::to_string(width) + "x" + std::to_string(height));
  }
  mjtByte* rgb = model->tex_rgb + model->tex_adr[texture];
  for (int row = 0; row < height; ++row) {
    for (int column = 0; column < width; ++column) {
      const std::uint8_t value =
          image[static_cast<std::size_t>((row * kTagPixels / height) * kTagPixels +
                                         column * kTagPixels / width)];
      mjtByte* texel = rgb + 3 * (static_cast<std::ptrdiff_t>(row) * width + column);
      texel[0] = texel[1] = texel[2] = value;
    }
  }
}

// Standard normal quantiles at the midpoints of 2^16 equal-probability bins:
// a 16-bit uniform index then is a normal draw (tails cut at 4.3 sigma, which
// a draw passes with probability 2e-5), four per engine output: far cheaper
// than a polar-method draw (two engine outputs, a log and a sqrt) per pixel.
const std::vector<float>& NormalQuantiles() {
  static const std::vector<float> table = [] {
    constexpr int kBins = 1 << 16;
    std::vector<float> quantiles(kBins);
    // Newton's method on the CDF, each bin starting from the previous
    // quantile: the CDF is concave above 0, so the steps never overshoot.
    double x = 0.0;
    for (int i = kBins / 2; i < kBins; ++i) {
      const double p = (i + 0.5) / kBins;
      for (int iteration = 0; iteration < 100; ++iteration) {
        const double cdf = 0.5 * std::erfc(-x / std::sqrt(2.0));
        const double density = std::exp(-0.5 * x * x) / std::sqrt(2.0 * M_PI);
        const double step = (cdf - p) / density;
        x -= step;
        if (std::abs(step) < 1e-13) break;
      }
      quantiles[static_cast<std::size_t>(i)] = static_cast<float>(x);
      quantiles[static_cast<std::size_t>(kBins - 1 - i)] = static_cast<float>(-x);
    }
    return quantiles;
  }();
  return table;
}

struct ModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct DataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};

class MujocoSceneCamera final : public SceneCamera {
 public:
  explicit MujocoSceneCamera(const MujocoSceneCameraConfig& config)
      : task_(config.environment.task),
        width_(config.width),
        height_(config.height),
        pixel_noise_(config.pixel_noise),
        noise_table_(&NormalQuantiles()) {
    const std::string path = mujoco_internal::ModelPathOf(config.environment);
    loaded_ = mujoco_internal::LoadModel(path, task_, config.environment.controller);

    // The camera's own model: its textures, field of view and buffer size
    // differ from the shared one's.
    struct CopyCall {
      const mjModel* source;
      mjModel* copy;
    } copy{loaded_->model, nullptr};
    if (!GuardedCall([](void* argument) {
          auto* call = static_cast<CopyCall*>(argument);
          call->copy = mj_copyModel(nullptr, call->source);
        }, &copy) || copy.copy == nullptr) {
      throw SimulationModelError("cannot copy MuJoCo model '" + path +
                                 "': " + LastErrorMessage());
    }
    model_.reset(copy.copy);
    camera_id_ = RequireName(model_.get(), path, mjOBJ_CAMERA, kCameraName, "camera");
    PaintTag(model_.get(), path, "static_tag", config.static_tag_image);
    PaintTag(model_.get(), path, "moving_tag", config.moving_tag_image);
    model_->cam_fovy[camera_id_] = config.fovy_degrees;
    model_->vis.global.offwidth = width_;
    model_->vis.global.offheight = height_;

    data_.reset(mujoco_internal::GuardedMakeData(model_.get()));
    if (data_ == nullptr) {
      throw SimulationModelError("cannot allocate MuJoCo data for '" + path +
                                 "': " + LastErrorMessage());
    }
    mjv_defaultOption(&option_);
    for (int group = 0; group < mjNGROUP; ++group) option_.sitegroup[group] = 0;
    mjv_defaultCamera(&camera_);
    camera_.type = mjCAMERA_FIXED;
    camera_.fixedcamid = camera_id_;
    mjv_defaultScene(&scene_);
    mjr_defaultContext(&context_);
    rgb_.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_) * 3);

    const double f = 0.5 * height_ / std::tan(0.5 * config.fovy_degrees * M_PI / 180.0);
    // OpenGL's symmetric frustum spans the whole viewport, whose edges are
    // pixel edges; in OpenCV's convention (pixel centres at integers) the
    // optical axis then passes through ((W - 1) / 2, (H - 1) / 2).
    intrinsics_ = CameraIntrinsics{.width = width_,
                                   .height = height_,
                                   .fx = f,
                                   .fy = f,
                                   .cx = 0.5 * (width_ - 1),
                                   .cy = 0.5 * (height_ - 1),
                                   .distortion = {}};
    try {
      StartOpenGl();
    } catch (...) {
      StopOpenGl();
      throw;
    }
  }

  ~MujocoSceneCamera() override { StopOpenGl(); }

 private:
  // Makes the EGL context current on the calling thread until destroyed.
  class Current {
   public:
    explicit Current(const MujocoSceneCamera& camera) : display_(camera.display_) {
      if (eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, camera.egl_context_) !=
          EGL_TRUE) {
        ThrowEgl("eglMakeCurrent (surfaceless)");
      }
    }
    ~Current() { eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT); }
    Current(const Current&) = delete;
    Current& operator=(const Current&) = delete;

   private:
    EGLDisplay display_;
  };

  void StartOpenGl() {
    display_ = SharedDisplay::Acquire();
    if (eglBindAPI(EGL_OPENGL_API) != EGL_TRUE) ThrowEgl("eglBindAPI(EGL_OPENGL_API)");
    // MuJoCo draws into its own framebuffer object: the config only has to
    // make an OpenGL context (surfaceless displays offer pbuffer configs).
    const EGLint attributes[] = {EGL_SURFACE_TYPE, EGL_PBUFFER_BIT, EGL_RENDERABLE_TYPE,
                                 EGL_OPENGL_BIT, EGL_NONE};
    EGLConfig egl_config = nullptr;
    EGLint count = 0;
    if (eglChooseConfig(display_, attributes, &egl_config, 1, &count) != EGL_TRUE || count < 1) {
      ThrowEgl("eglChooseConfig (an OpenGL config)");
    }
    // MuJoCo 2.2's renderer uses the fixed-function pipeline: a compatibility
    // profile, which is what a context without version attributes gets.
    egl_context_ = eglCreateContext(display_, egl_config, EGL_NO_CONTEXT, nullptr);
    if (egl_context_ == EGL_NO_CONTEXT) ThrowEgl("eglCreateContext (OpenGL)");

    const Current current(*this);
    RenderCall call;
    call.model = model_.get();
    call.context = &context_;
    if (!GuardedCall(MakeContext, &call)) {
      throw ExternalError(std::string("scene camera: mjr_makeContext failed: ") +
                          LastErrorMessage() + "; " + kPackages);
    }
    context_made_ = true;
    if (!GuardedCall([](void* self) {
          auto* camera = static_cast<MujocoSceneCamera*>(self);
          mjv_makeScene(camera->model_.get(), &camera->scene_, 200);
        }, this)) {
      throw ExternalError(std::string("scene camera: mjv_makeScene failed: ") + LastErrorMessage());
    }
    scene_made_ = true;
    if (context_.offWidth < width_ || context_.offHeight < height_) {
      throw ExternalError("scene camera: the offscreen buffer is " +
                          std::to_string(context_.offWidth) + "x" +
                          std::to_string(context_.offHeight) + ", smaller than the requested " +
                          std::to_string(width_) + "x" + std::to_string(height_));
    }
  }

  void StopOpenGl() noexcept {
    if (scene_made_) mjv_freeScene(&scene_);
    scene_made_ = false;
    if (egl_context_ != EGL_NO_CONTEXT) {
      if (context_made_ &&
          eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, egl_context_) == EGL_TRUE) {
        RenderCall call;
        call.context = &context_;
        GuardedCall(FreeContext, &call);
        eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
      }
      eglDestroyContext(display_, egl_context_);
      egl_context_ = EGL_NO_CONTEXT;
    }
    context_made_ = false;
    display_ = EGL_NO_DISPLAY;
  }

  void DoRender(std::uint64_t episode_seed, const Observation& observation, int frame_index,
                CameraFrame* frame) override {
    if (frame == nullptr) throw InvalidArgument("SceneCamera::Render: frame is null");
    // The task as it stands: the object where the environment put it for
    // this seed, the joints and the end effector as observed.
    mujoco_internal::PlaceObject(*loaded_, mujoco_internal::DrawEpisodeScene(task_, episode_seed),
                                 data_.get());
    for (int i = 0; i < 3; ++i) {
      data_->qpos[loaded_->ee_qpos[static_cast<std::size_t>(i)]] = observation.p_world_ee(i);
    }
    data_->qpos[loaded_->object_qpos] = observation.object_joint;
    if (loaded_->handle_qpos >= 0) data_->qpos[loaded_->handle_qpos] = observation.auxiliary_joint;

    {
      const Current current(*this);
      RenderCall call;
      call.model = model_.get();
      call.data = data_.get();
      call.option = &option_;
      call.camera = &camera_;
      call.scene = &scene_;
      call.context = &context_;
      call.viewport = mjrRect{0, 0, width_, height_};
      call.rgb = rgb_.data();
      if (!GuardedCall(DrawScene, &call)) {
        throw ExternalError(std::string("scene camera: rendering failed: ") + LastErrorMessage());
      }
    }

    frame->width = width_;
    frame->height = height_;
    frame->gray.resize(static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_));
    frame->time = observation.time;
    frame->sequence = frame_index;
    ToGray(episode_seed, frame_index, frame->gray.data());
  }

  // ITU-R BT.601 luma (OpenCV's weights), rows flipped (OpenGL reads bottom
  // row first), plus Gaussian noise from the seed and the frame index.
  void ToGray(std::uint64_t episode_seed, int frame_index, std::uint8_t* gray) const {
    RandomEngine rng(DeriveSeed(DeriveSeed(episode_seed, 0x63616d65),
                                static_cast<std::uint64_t>(static_cast<std::int64_t>(frame_index))));
    const float* normal = noise_table_->data();
    const float sigma = static_cast<float>(pixel_noise_);
    std::uint64_t bits = 0;
    int unused_draws = 0;
    for (int row = 0; row < height_; ++row) {
      const unsigned char* source =
          rgb_.data() + 3 * static_cast<std::size_t>(height_ - 1 - row) * width_;
      std::uint8_t* target = gray + static_cast<std::size_t>(row) * width_;
      for (int column = 0; column < width_; ++column) {
        const unsigned char* p = source + 3 * column;
        const int luma = (299 * p[0] + 587 * p[1] + 114 * p[2] + 500) / 1000;
        if (sigma == 0.0f) {
          target[column] = static_cast<std::uint8_t>(luma);
          continue;
        }
        if (unused_draws == 0) {
          bits = rng();
          unused_draws = 4;
        }
        const float value = std::nearbyint(static_cast<float>(luma) + sigma * normal[bits & 0xffff]);
        bits >>= 16;
        --unused_draws;
        target[column] = static_cast<std::uint8_t>(std::clamp(value, 0.0f, 255.0f));
      }
    }
  }

  const CameraIntrinsics& DoIntrinsics() const override { return intrinsics_; }

  MujocoTaskParameters task_;
  int width_;
  int height_;
  double pixel_noise_;
  const std::vector<float>* noise_table_;
  std::shared_ptr<const LoadedModel> loaded_;
  std::unique_ptr<mjModel, ModelDeleter> model_;
  std::unique_ptr<mjData, DataDeleter> data_;
  int camera_id_ = -1;
  mjvOption option_{};
  mjvCamera camera_{};
  mjvScene scene_{};
  mjrContext context_{};
  bool scene_made_ = false;
  bool context_made_ = false;
  EGLDisplay display_ = EGL_NO_DISPLAY;
  EGLContext egl_context_ = EGL_NO_CONTEXT;
  std::vector<unsigned char> rgb_;
  CameraIntrinsics intrinsics_;
};

bool Fail(std::string* error, const std::string& message) {
  if (error != nullptr) *error = message;
  return false;
}

}  // namespace

bool MujocoSceneCameraConfig::IsValid(std::string* error) const {
  std::string why;
  if (!environment.task.IsValid(&why)) return Fail(error, "environment.task: " + why);
  if (!environment.controller.IsValid(&why)) return Fail(error, "environment.controller: " + why);
  if (width < 16 || height < 16 || width > 8192 || height > 8192) {
    return Fail(error, "image size " + std::to_string(width) + "x" + std::to_string(height) +
                           " must be within 16..8192 pixels per side");
  }
  if (!(fovy_degrees > 1.0 && fovy_degrees < 170.0)) {
    return Fail(error, "fovy_degrees = " + std::to_string(fovy_degrees) + " must be in (1, 170)");
  }
  const std::size_t tag_bytes = static_cast<std::size_t>(kTagPixels * kTagPixels);
  if (static_tag_image.size() != tag_bytes) {
    return Fail(error, "static_tag_image has " + std::to_string(static_tag_image.size()) +
                           " bytes, a 10 x 10 tag image needs 100");
  }
  if (moving_tag_image.size() != tag_bytes) {
    return Fail(error, "moving_tag_image has " + std::to_string(moving_tag_image.size()) +
                           " bytes, a 10 x 10 tag image needs 100");
  }
  if (!(pixel_noise >= 0.0) || !std::isfinite(pixel_noise)) {
    return Fail(error, "pixel_noise = " + std::to_string(pixel_noise) + " must be finite and >= 0");
  }
  return true;
}

SceneTagLayout DefaultSceneTagLayout(std::string_view task_name) {
  // As placed in the shipped models (see docs/tasks.md, "Rendered scenes").
  if (task_name == "hatch") {
    // Both tags face up; the panel slides along +x = the tag's x.
    return SceneTagLayout{.static_tag_size = 0.08,
                          .moving_tag_size = 0.08,
                          .rotation = false,
                          .axis_in_static_tag = Eigen::Vector3d::UnitX()};
  }
  if (task_name == "drawer") {
    // Both face the robot (-x); the drawer comes out of the tag's plane,
    // towards the camera: -z in the tag's frame.
    return SceneTagLayout{.static_tag_size = 0.064,
                          .moving_tag_size = 0.064,
                          .rotation = false,
                          .axis_in_static_tag = -Eigen::Vector3d::UnitZ()};
  }
  if (task_name == "door") {
    // Both face the robot when closed; the hinge axis is world -z, the
    // tag's y (down).
    return SceneTagLayout{.static_tag_size = 0.08,
                          .moving_tag_size = 0.08,
                          .rotation = true,
                          .axis_in_static_tag = Eigen::Vector3d::UnitY()};
  }
  std::string known;
  for (const std::string& name : MujocoTaskNames()) known += (known.empty() ? "" : ", ") + name;
  throw InvalidArgument("DefaultSceneTagLayout: unknown task '" + std::string(task_name) +
                        "' (known: " + known + ")");
}

std::unique_ptr<SceneCamera> MakeMujocoSceneCamera(const MujocoSceneCameraConfig& config) {
  std::string error;
  if (!config.IsValid(&error)) throw InvalidArgument("MujocoSceneCameraConfig: " + error);
  return std::make_unique<MujocoSceneCamera>(config);
}

}  // namespace boptgmm
