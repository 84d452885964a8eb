// Camera sources over OpenCV's videoio and imgcodecs: a V4L2 device, a video
// file and a folder of images, each delivering grey frames with a time.

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <mutex>
#include <sstream>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/core/utils/logger.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/application/ports/camera.h"
#include "vision_io.h"

namespace boptgmm {
namespace vision {

std::vector<std::filesystem::path> ListImageFiles(const std::string& folder) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    throw SensorUnavailable("images folder '" + folder + "' does not exist or is not a folder");
  }
  std::vector<fs::path> files;
  fs::directory_iterator it(folder, ec);
  if (ec) throw SensorUnavailable("images folder '" + folder + "' cannot be read: " + ec.message());
  for (const fs::directory_entry& entry : it) {
    if (!entry.is_regular_file(ec)) continue;
    std::string extension = entry.path().extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (extension == ".png" || extension == ".jpg" || extension == ".jpeg" || extension == ".pgm" ||
        extension == ".bmp") {
      files.push_back(entry.path());
    }
  }
  std::sort(files.begin(), files.end(),
            [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
  return files;
}

namespace {

// Silences OpenCV's log while at least one decode runs. The level is
// global: a count keeps overlapping decodes on several threads from
// restoring it early or restoring "silent" for good.
class QuietOpenCvLog {
 public:
  QuietOpenCvLog() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (active_++ == 0) saved_ = cv::utils::logging::setLogLevel(cv::utils::logging::LOG_LEVEL_SILENT);
  }
  ~QuietOpenCvLog() {
    const std::lock_guard<std::mutex> lock(mutex_);
    if (--active_ == 0) cv::utils::logging::setLogLevel(saved_);
  }
  QuietOpenCvLog(const QuietOpenCvLog&) = delete;
  QuietOpenCvLog& operator=(const QuietOpenCvLog&) = delete;

 private:
  static inline std::mutex mutex_;
  static inline int active_ = 0;
  static inline cv::utils::logging::LogLevel saved_ = cv::utils::logging::LOG_LEVEL_WARNING;
};

}  // namespace

CameraSourceConfig CameraAtCalibratedSize(const CameraSourceConfig& config, const CameraIntrinsics& intrinsics) {
  CameraSourceConfig asked = config;
  if (config.uri.rfind("v4l2:", 0) == 0 && config.width == 0 && config.height == 0) {
    asked.width = intrinsics.width;
    asked.height = intrinsics.height;
  }
  return asked;
}

std::string ReadGrayImage(const std::filesystem::path& file, cv::Mat* image) {
  const QuietOpenCvLog quiet;
  try {
    *image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception& e) {
    // imread throws for a header it refuses, e.g. one claiming more pixels
    // than it will allocate.
    image->release();
    if (e.err.find("CV_IO_MAX_IMAGE_PIXELS") != std::string::npos) {
      return "cannot be decoded: its header claims more pixels than OpenCV's limit "
             "(CV_IO_MAX_IMAGE_PIXELS, 2^30 unless set in the environment)";
    }
    return "cannot be decoded: " + e.err;
  }
  if (image->empty()) return "cannot be decoded";
  return "";
}

void StoreGray(const cv::Mat& image, const std::string& what, CameraFrame* frame) {
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)) {
    throw SensorUnavailable(what + ": unsupported pixel format (depth " + std::to_string(image.depth()) +
                            ", " + std::to_string(image.channels()) +
                            " channels); expected 8-bit grey, BGR or BGRA");
  }
  frame->width = image.cols;
  frame->height = image.rows;
  frame->gray.resize(static_cast<std::size_t>(image.cols) * static_cast<std::size_t>(image.rows));
  // A header over the frame's own buffer: cvtColor and copyTo write into it
  // without reallocating, since size and type already match.
  cv::Mat gray(image.rows, image.cols, CV_8UC1, frame->gray.data());
  if (image.channels() == 1) {
    image.copyTo(gray);
  } else {
    cv::cvtColor(image, gray, image.channels() == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  }
}

}  // namespace vision

namespace {

std::string FourccText(double value) {
  const int code = static_cast<int>(value);
  std::string text;
  for (int i = 0; i < 4; ++i) {
    const char c = static_cast<char>((code >> (8 * i)) & 0xff);
    text += (c >= 32 && c < 127) ? c : '?';
  }
  return text;
}

std::string Number(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// A V4L2 device, opened by number or device path.
class V4l2Source final : public CameraSource {
 public:
  explicit V4l2Source(const CameraSourceConfig& config) : device_(config.uri.substr(5)) {
    bool is_number = !device_.empty() && std::all_of(device_.begin(), device_.end(), [](unsigned char c) {
      return std::isdigit(c) != 0;
    });
    if (device_.empty()) throw SensorUnavailable("camera '" + config.uri + "': no device after 'v4l2:'");
    const std::string path = is_number ? "/dev/video" + device_ : device_;
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
      throw SensorUnavailable("camera '" + config.uri + "': " + path + " does not exist");
    }
    const bool opened = is_number ? capture_.open(std::stoi(device_), cv::CAP_V4L2)
                                  : capture_.open(path, cv::CAP_V4L2);
    if (!opened || !capture_.isOpened()) {
      throw SensorUnavailable("camera '" + config.uri + "': V4L2 cannot open " + path +
                              " (in use by another program, or not a capture device?)");
    }
    device_ = path;
    if (!config.fourcc.empty()) {
      if (config.fourcc.size() != 4) {
        throw SensorUnavailable("camera '" + config.uri + "': fourcc '" + config.fourcc + "' is not 4 characters");
      }
      capture_.set(cv::CAP_PROP_FOURCC, cv::VideoWriter::fourcc(config.fourcc[0], config.fourcc[1],
                                                                config.fourcc[2], config.fourcc[3]));
    }
    if (config.width > 0) capture_.set(cv::CAP_PROP_FRAME_WIDTH, config.width);
    if (config.height > 0) capture_.set(cv::CAP_PROP_FRAME_HEIGHT, config.height);
    if (config.fps > 0.0) capture_.set(cv::CAP_PROP_FPS, config.fps);
    // Read back what the device agreed to: a device that cannot give the
    // calibrated size is unusable, not silently rescaled.
    width_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_WIDTH));
    height_ = static_cast<int>(capture_.get(cv::CAP_PROP_FRAME_HEIGHT));
    fps_ = capture_.get(cv::CAP_PROP_FPS);
    fourcc_ = FourccText(capture_.get(cv::CAP_PROP_FOURCC));
    if ((config.width > 0 && width_ != config.width) || (config.height > 0 && height_ != config.height)) {
      throw SensorUnavailable("camera '" + config.uri + "': asked for " + std::to_string(config.width) + "x" +
                              std::to_string(config.height) + ", the device delivers " +
                              std::to_string(width_) + "x" + std::to_string(height_));
    }
    if (!config.fourcc.empty() && fourcc_ != config.fourcc) {
      throw SensorUnavailable("camera '" + config.uri + "': asked for pixel format " + config.fourcc +
                              ", the device delivers " + fourcc_);
    }
  }

 private:
  bool DoRead(CameraFrame* frame) override {
    if (!capture_.read(image_) || image_.empty()) {
      throw SensorUnavailable("camera " + device_ + " stopped delivering frames after " +
                              std::to_string(sequence_) + " frames");
    }
    const auto now = std::chrono::steady_clock::now().time_since_epoch();
    if (image_.cols != width_ || image_.rows != height_) {
      throw SensorUnavailable("camera " + device_ + " delivered a " + std::to_string(image_.cols) + "x" +
                              std::to_string(image_.rows) + " frame, expected " + std::to_string(width_) +
                              "x" + std::to_string(height_));
    }
    vision::StoreGray(image_, "camera " + device_, frame);
    frame->time = std::chrono::duration<double>(now);
    frame->sequence = sequence_++;
    return true;
  }

  std::string DoDescribe() const override {
    return "v4l2 " + device_ + " " + std::to_string(width_) + "x" + std::to_string(height_) + " " + fourcc_ +
           " " + Number(fps_) + " fps";
  }

  std::string device_;
  cv::VideoCapture capture_;
  cv::Mat image_;
  int width_ = 0;
  int height_ = 0;
  double fps_ = 0.0;
  std::string fourcc_;
  std::int64_t sequence_ = 0;
};

// A video file, read frame by frame at its presentation times.
class VideoFileSource final : public CameraSource {
 public:
  explicit VideoFileSource(const CameraSourceConfig& config) : path_(config.uri.substr(6)) {
    std::error_code ec;
    if (path_.empty()) throw SensorUnavailable("camera '" + config.uri + "': no file after 'video:'");
    if (!std::filesystem::is_regular_file(path_, ec)) {
      throw SensorUnavailable("video file '" + path_ + "' does not exist or is not a file");
    }
    // FFmpeg first (it reads the common containers and gives presentation
    // times), then GStreamer. Not CAP_ANY: it also tries gphoto2, which
    // enumerates the USB bus (and could open a camera attached to it) and
    // leaks libusb's device list (LeakSanitizer), for a file that is no video.
    const bool opened = capture_.open(path_, cv::CAP_FFMPEG) || capture_.open(path_, cv::CAP_GSTREAMER);
    if (!opened || !capture_.isOpened()) {
      throw SensorUnavailable("video file '" + path_ + "' cannot be opened (not a video OpenCV can decode)");
    }
    fps_ = capture_.get(cv::CAP_PROP_FPS);
  }

 private:
  bool DoRead(CameraFrame* frame) override {
    if (!capture_.read(image_) || image_.empty()) return false;
    double seconds = capture_.get(cv::CAP_PROP_POS_MSEC) / 1000.0;
    // A backend without timestamps reports 0 for every frame: then the
    // nominal rate gives the time.
    if (sequence_ > 0 && !(seconds > last_seconds_) && fps_ > 0.0) seconds = static_cast<double>(sequence_) / fps_;
    last_seconds_ = seconds;
    vision::StoreGray(image_, "video file '" + path_ + "' frame " + std::to_string(sequence_), frame);
    frame->time = std::chrono::duration<double>(seconds);
    frame->sequence = sequence_++;
    return true;
  }

  std::string DoDescribe() const override { return "video " + path_ + " (" + Number(fps_) + " fps)"; }

  std::string path_;
  cv::VideoCapture capture_;
  cv::Mat image_;
  double fps_ = 0.0;
  double last_seconds_ = 0.0;
  std::int64_t sequence_ = 0;
};

// A folder of images, sorted by name, at a nominal rate.
class ImageFolderSource final : public CameraSource {
 public:
  explicit ImageFolderSource(const CameraSourceConfig& config)
      : folder_(config.uri.substr(7)), fps_(config.images_fps) {
    if (folder_.empty()) throw SensorUnavailable("camera '" + config.uri + "': no folder after 'images:'");
    if (!(fps_ > 0.0) || !std::isfinite(fps_)) {
      throw SensorUnavailable("camera '" + config.uri + "': images_fps must be > 0, got " + Number(fps_));
    }
    files_ = vision::ListImageFiles(folder_);
    if (files_.empty()) {
      throw SensorUnavailable("images folder '" + folder_ + "' holds no .png, .jpg, .jpeg, .pgm or .bmp file");
    }
  }

 private:
  bool DoRead(CameraFrame* frame) override {
    if (next_ >= files_.size()) return false;
    const std::string file = files_[next_].string();
    if (const std::string why = vision::ReadGrayImage(files_[next_], &image_); !why.empty()) {
      throw SensorUnavailable("image '" + file + "' " + why);
    }
    vision::StoreGray(image_, "image '" + file + "'", frame);
    frame->time = std::chrono::duration<double>(static_cast<double>(next_) / fps_);
    frame->sequence = static_cast<std::int64_t>(next_);
    ++next_;
    return true;
  }

  std::string DoDescribe() const override {
    return "images " + folder_ + " (" + std::to_string(files_.size()) + " files at " + Number(fps_) + " fps)";
  }

  std::string folder_;
  double fps_;
  std::vector<std::filesystem::path> files_;
  std::size_t next_ = 0;
  cv::Mat image_;
};

bool StartsWith(const std::string& text, const std::string& prefix) {
  return text.compare(0, prefix.size(), prefix) == 0;
}

}  // namespace

std::unique_ptr<CameraSource> OpenCameraSource(const CameraSourceConfig& config) {
  if (StartsWith(config.uri, "v4l2:")) return std::make_unique<V4l2Source>(config);
  if (StartsWith(config.uri, "video:")) return std::make_unique<VideoFileSource>(config);
  if (StartsWith(config.uri, "images:")) return std::make_unique<ImageFolderSource>(config);
  throw SensorUnavailable("camera '" + config.uri +
                          "': unknown source; use v4l2:/dev/videoN, v4l2:N, video:PATH or images:DIR");
}

}  // namespace boptgmm
