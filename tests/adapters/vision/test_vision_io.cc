// The vision adapter's I/O: camera sources (image folder, video file, V4L2
// device), calibration files and chessboard calibration, the sensor
// configuration file. Bad input must give an error naming what and where.

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "adapters/temp_dir.h"
#include "adapters/vision/drawn_chessboard.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"

namespace boptgmm {
namespace {

using Catch::Matchers::Contains;
using testing::RenderChessboard;
using testing::Rotation;
using testing::TempDir;
using testing::WriteText;

// The message of the E that `f` throws, or a note that it threw none.
template <typename E>
std::string MessageOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "(no exception of the expected type)";
}

std::unique_ptr<CameraSource> Open(const std::string& uri, double images_fps = 30.0) {
  CameraSourceConfig config;
  config.uri = uri;
  config.images_fps = images_fps;
  return OpenCameraSource(config);
}

// What `f` writes to file descriptor 2 (OpenCV's and libpng's log lines go
// there directly, not through std::cerr).
std::string StderrOf(const std::function<void()>& f, const std::filesystem::path& scratch) {
  std::fflush(stderr);
  const int saved = ::dup(2);
  std::FILE* sink = std::fopen(scratch.c_str(), "w");
  ::dup2(::fileno(sink), 2);
  try {
    f();
  } catch (...) {
  }
  std::fflush(stderr);
  ::dup2(saved, 2);
  ::close(saved);
  std::fclose(sink);
  return testing::ReadText(scratch);
}

TEST_CASE("An image folder is read in name order, in grey, at index / images_fps", "[adapters][vision]") {
  TempDir dir;
  // Written out of order, in three formats, one in colour; a text file is skipped.
  cv::imwrite((dir / "b.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(20)));
  cv::imwrite((dir / "a.bmp").string(), cv::Mat(48, 64, CV_8UC3, cv::Scalar(10, 10, 10)));
  cv::imwrite((dir / "c.pgm").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(30)));
  WriteText(dir / "notes.txt", "not an image");

  const auto source = Open("images:" + dir.path().string(), 10.0);
  CHECK_THAT(source->Describe(), Contains(dir.path().string()) && Contains("3 files"));
  CameraFrame frame;
  for (int i = 0; i < 3; ++i) {
    REQUIRE(source->Read(&frame));
    CHECK(frame.width == 64);
    CHECK(frame.height == 48);
    REQUIRE(frame.gray.size() == 64U * 48U);
    CHECK(static_cast<int>(frame.gray[100]) == 10 * (i + 1));
    CHECK(frame.sequence == i);
    CHECK(frame.time.count() == Approx(0.1 * i).margin(1e-12));
  }
  CHECK_FALSE(source->Read(&frame));
}

TEST_CASE("A folder image that cannot be decoded is named in the error", "[adapters][vision]") {
  TempDir dir;
  cv::imwrite((dir / "000.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(20)));
  WriteText(dir / "001.png", "this is not a PNG");
  const auto source = Open("images:" + dir.path().string());
  CameraFrame frame;
  REQUIRE(source->Read(&frame));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { source->Read(&frame); }),
             Contains("001.png") && Contains("cannot be decoded"));
}

TEST_CASE("A folder image over OpenCV's pixel limit is named in the error", "[adapters][vision]") {
  TempDir dir;
  testing::WritePngHeaderOnly(dir / "a_bomb.png", 60000, 60000);
  const auto source = Open("images:" + dir.path().string());
  CameraFrame frame;
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { source->Read(&frame); }),
             Contains("a_bomb.png") && Contains("cannot be decoded") && Contains("CV_IO_MAX_IMAGE_PIXELS"));
}

TEST_CASE("A folder image gone after listing gives the adapter's error and no OpenCV log line", "[adapters][vision]") {
  TempDir dir;
  std::filesystem::create_directory(dir / "frames");
  cv::imwrite((dir / "frames" / "000.png").string(), cv::Mat(48, 64, CV_8UC1, cv::Scalar(20)));
  const auto source = Open("images:" + (dir / "frames").string());
  std::filesystem::remove(dir / "frames" / "000.png");
  CameraFrame frame;
  std::string message;
  // OpenCV would log "imread_(...): can't open/read file" as a warning.
  const std::string logged = StderrOf(
      [&] { message = MessageOf<SensorUnavailable>([&] { source->Read(&frame); }); }, dir / "stderr.txt");
  CHECK_THAT(message, Contains("000.png") && Contains("cannot be decoded"));
  CHECK(logged.empty());
}

TEST_CASE("Sources that cannot be opened say which and why", "[adapters][vision]") {
  TempDir dir;
  std::filesystem::create_directory(dir / "empty");
  WriteText(dir / "text.mp4", "not a video");
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("images:" + (dir / "empty").string()); }),
             Contains((dir / "empty").string()) && Contains("holds no"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("images:" + (dir / "missing").string()); }),
             Contains((dir / "missing").string()) && Contains("does not exist"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("video:" + (dir / "missing.mp4").string()); }),
             Contains("missing.mp4") && Contains("does not exist"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("video:" + (dir / "text.mp4").string()); }),
             Contains("text.mp4") && Contains("cannot be opened"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("v4l2:/dev/video99"); }), Contains("/dev/video99"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("v4l2:99"); }), Contains("/dev/video99"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("rtsp://camera"); }),
             Contains("rtsp://camera") && Contains("unknown source"));
  CHECK_THAT(MessageOf<SensorUnavailable>([&] { Open("images:" + dir.path().string(), 0.0); }),
             Contains("images_fps"));
}

TEST_CASE("A video file is read frame by frame at its presentation times", "[adapters][vision]") {
  TempDir dir;
  const std::string path = (dir / "clip.avi").string();
  {
    cv::VideoWriter writer(path, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 30.0, cv::Size(160, 120), true);
    REQUIRE(writer.isOpened());
    for (int i = 0; i < 12; ++i) writer.write(cv::Mat(120, 160, CV_8UC3, cv::Scalar::all(20.0 * i)));
  }
  const auto source = Open("video:" + path);
  CHECK_THAT(source->Describe(), Contains("clip.avi"));
  CameraFrame frame;
  int frames = 0;
  while (source->Read(&frame)) {
    CHECK(frame.width == 160);
    CHECK(frame.height == 120);
    CHECK(frame.sequence == frames);
    CHECK(frame.time.count() == Approx(frames / 30.0).margin(1e-3));
    // MJPEG is lossy: the grey level within a few counts.
    CHECK(std::abs(static_cast<int>(frame.gray[160 * 60 + 80]) - 20 * frames) <= 3);
    ++frames;
  }
  CHECK(frames == 12);
}

// ------------------------------------------------------------ calibration --

CameraIntrinsics SomeIntrinsics() {
  return CameraIntrinsics{.width = 640, .height = 480, .fx = 612.25, .fy = 611.0625, .cx = 318.3, .cy = 241.7,
                          .distortion = {0.1, -0.25, 0.001, -0.002, 0.05}};
}

TEST_CASE("A saved calibration loads back to the same numbers, and no temporary file is left", "[adapters][vision]") {
  TempDir dir;
  const std::string path = (dir / "camera.yaml").string();
  SaveCameraCalibration(path, SomeIntrinsics(), 0.21);
  const CameraIntrinsics loaded = LoadCameraCalibration(path);
  const CameraIntrinsics expected = SomeIntrinsics();
  CHECK(loaded.width == expected.width);
  CHECK(loaded.height == expected.height);
  CHECK(loaded.fx == expected.fx);
  CHECK(loaded.fy == expected.fy);
  CHECK(loaded.cx == expected.cx);
  CHECK(loaded.cy == expected.cy);
  CHECK(loaded.distortion == expected.distortion);
  CHECK_THAT(testing::ReadText(path), Contains("avg_reprojection_error"));
  CHECK(testing::TemporaryFiles(dir.path()).empty());
  CHECK_THAT(MessageOf<SensorConfigError>([&] { SaveCameraCalibration((dir / "no" / "c.yaml").string(), expected, -1); }),
             Contains("c.yaml"));
}

TEST_CASE("Calibrations as OpenCV's sample and ROS's camera_calibration write them are read", "[adapters][vision]") {
  TempDir dir;
  WriteText(dir / "opencv.yml",
            "%YAML:1.0\n---\ncalibration_time: \"Fri Dec 18\"\nimage_width: 1280\nimage_height: 720\n"
            "flags: 0\ncamera_matrix: !!opencv-matrix\n   rows: 3\n   cols: 3\n   dt: d\n"
            "   data: [ 9.1e+02, 0., 6.405e+02, 0., 9.12e+02, 3.6e+02, 0., 0., 1. ]\n"
            "distortion_coefficients: !!opencv-matrix\n   rows: 5\n   cols: 1\n   dt: d\n"
            "   data: [ 0.11, -0.2, 0.001, 0.002, 0.03 ]\navg_reprojection_error: 0.3\n");
  WriteText(dir / "ost.yaml",
            "image_width: 640\nimage_height: 480\ncamera_name: narrow_stereo\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
            "  data: [600.5, 0, 320.25, 0, 601.5, 240.75, 0, 0, 1]\ndistortion_model: plumb_bob\n"
            "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [-0.1, 0.05, 0, 0, 0]\n"
            "rectification_matrix:\n  rows: 3\n  cols: 3\n  data: [1, 0, 0, 0, 1, 0, 0, 0, 1]\n"
            "projection_matrix:\n  rows: 3\n  cols: 4\n  data: [600.5, 0, 320.25, 0, 0, 601.5, 240.75, 0, 0, 0, 1, 0]\n");
  const CameraIntrinsics opencv = LoadCameraCalibration((dir / "opencv.yml").string());
  CHECK(opencv.width == 1280);
  CHECK(opencv.height == 720);
  CHECK(opencv.fx == 910.0);
  CHECK(opencv.fy == 912.0);
  CHECK(opencv.cx == 640.5);
  CHECK(opencv.cy == 360.0);
  CHECK(opencv.distortion == std::vector<double>{0.11, -0.2, 0.001, 0.002, 0.03});
  const CameraIntrinsics ros = LoadCameraCalibration((dir / "ost.yaml").string());
  CHECK(ros.width == 640);
  CHECK(ros.fx == 600.5);
  CHECK(ros.fy == 601.5);
  CHECK(ros.cx == 320.25);
  CHECK(ros.cy == 240.75);
  CHECK(ros.distortion == std::vector<double>{-0.1, 0.05, 0.0, 0.0, 0.0});
}

TEST_CASE("A missing or corrupt calibration file names the file and the field", "[adapters][vision]") {
  TempDir dir;
  const std::string good_k = "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 320, 0, 600, 240, 0, 0, 1]\n";
  const std::string good_d = "distortion_coefficients:\n  rows: 1\n  cols: 5\n  data: [0, 0, 0, 0, 0]\n";
  const std::string size = "image_width: 640\nimage_height: 480\n";
  const auto message = [&](const std::string& name, const std::string& text) {
    WriteText(dir / name, text);
    return MessageOf<SensorConfigError>([&] { LoadCameraCalibration((dir / name).string()); });
  };
  CHECK_THAT(MessageOf<SensorConfigError>([&] { LoadCameraCalibration((dir / "none.yaml").string()); }),
             Contains("none.yaml") && Contains("does not exist"));
  CHECK_THAT(message("garbage.yaml", "camera_matrix: [1, 2\n  }}} :::\n"), Contains("garbage.yaml"));
  CHECK_THAT(message("no_k.yaml", size + good_d), Contains("no_k.yaml") && Contains("camera_matrix is missing"));
  CHECK_THAT(message("no_width.yaml", "image_height: 480\n" + good_k + good_d), Contains("image_width is missing"));
  CHECK_THAT(message("k2x2.yaml", size + "camera_matrix:\n  rows: 2\n  cols: 2\n  data: [600, 0, 0, 600]\n" + good_d),
             Contains("camera_matrix must be 3x3"));
  CHECK_THAT(message("kcount.yaml", size + "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 320]\n" + good_d),
             Contains("camera_matrix is 3x3 but holds 3 numbers"));
  CHECK_THAT(message("nan.yaml", size + "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [.nan, 0, 320, 0, 600, 240, 0, 0, 1]\n" + good_d),
             Contains("nan.yaml") && Contains("camera_matrix data[0]"));
  CHECK_THAT(message("d2x3.yaml", size + good_k + "distortion_coefficients:\n  rows: 2\n  cols: 3\n  data: [0, 0, 0, 0, 0, 0]\n"),
             Contains("distortion_coefficients must be 1xN or Nx1"));
  CHECK_THAT(message("d3.yaml", size + good_k + "distortion_coefficients:\n  rows: 1\n  cols: 3\n  data: [0, 0, 0]\n"),
             Contains("d3.yaml") && Contains("distortion needs 0, 4, 5 or 8"));
  CHECK_THAT(message("skew.yaml", size + "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 2, 320, 0, 600, 240, 0, 0, 1]\n"),
             Contains("no skew"));
  CHECK_THAT(message("big_size.yaml", "image_width: 640\nimage_height: 100001\n" + good_k + good_d),
             Contains("big_size.yaml") && Contains("image_height must be an integer in [1, 100000]"));
  CHECK_THAT(message("outside.yaml", size + "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 900, 0, 600, 240, 0, 0, 1]\n"),
             Contains("outside.yaml") && Contains("principal point"));
}

TEST_CASE("Calibration integers that do not fit an int are refused, not wrapped", "[adapters][vision]") {
  TempDir dir;
  const std::string good_k = "camera_matrix:\n  rows: 3\n  cols: 3\n  data: [600, 0, 320, 0, 600, 240, 0, 0, 1]\n";
  const auto message = [&](const std::string& name, const std::string& text) {
    WriteText(dir / name, text);
    return MessageOf<SensorConfigError>([&] { LoadCameraCalibration((dir / name).string()); });
  };
  // Each wraps to a plausible value when read as a 32-bit int.
  CHECK_THAT(message("w.yaml", "image_width: 4294967936\nimage_height: 480\n" + good_k),
             Contains("w.yaml") && Contains("image_width (line 1) is 4294967936"));
  CHECK_THAT(message("w2.yaml", "image_width: 99999999999\nimage_height: 480\n" + good_k),
             Contains("image_width") && Contains("99999999999"));
  CHECK_THAT(message("h.yaml", "image_width: 640\nimage_height: -4294966816\n" + good_k),
             Contains("h.yaml") && Contains("image_height (line 2) is -4294966816"));
  CHECK_THAT(message("rows.yaml", "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 4294967299\n"
                                  "  cols: 3\n  data: [600, 0, 320, 0, 600, 240, 0, 0, 1]\n"),
             Contains("rows.yaml") && Contains("rows (line 4) is 4294967299"));
  CHECK_THAT(message("data.yaml", "image_width: 640\nimage_height: 480\ncamera_matrix:\n  rows: 3\n  cols: 3\n"
                                  "  data: [4294967896, 0, 320, 0, 600, 240, 0, 0, 1]\n"),
             Contains("data (line 6) is 4294967896"));
  // Reals with long fractions or exponents, and numbers in quoted strings, are not integers.
  WriteText(dir / "fine.yaml", "calibration_time: \"99999999999999\"\nimage_width: 640\nimage_height: 480\n"
                               "camera_matrix:\n  rows: 3\n  cols: 3\n"
                               "  data: [600.12345678901234567, 0, 3.2e+02, 0, 600, 240, 0, 0, 1]\n");
  const CameraIntrinsics fine = LoadCameraCalibration((dir / "fine.yaml").string());
  CHECK(fine.width == 640);
  CHECK(fine.fx == Approx(600.12345678901234567));
  CHECK(fine.cx == 320.0);
}

TEST_CASE("Chessboard options bound the corner counts and the square edge", "[adapters][vision]") {
  std::string why;
  CHECK(ChessboardOptions{.inner_columns = 100, .inner_rows = 2, .square_size = 1.0}.IsValid(&why));
  CHECK_FALSE(ChessboardOptions{.inner_columns = 101, .inner_rows = 6, .square_size = 0.025}.IsValid(&why));
  CHECK_THAT(why, Contains("2 to 100") && Contains("101x6"));
  CHECK_FALSE(ChessboardOptions{.inner_columns = 9, .inner_rows = 100000, .square_size = 0.025}.IsValid(&why));
  CHECK_THAT(why, Contains("9x100000"));
  CHECK_FALSE(ChessboardOptions{.inner_columns = 9, .inner_rows = 6, .square_size = 1e308}.IsValid(&why));
  CHECK_THAT(why, Contains("square_size") && Contains("1e+308"));
  CHECK_FALSE(ChessboardOptions{.inner_columns = 9, .inner_rows = 6, .square_size = 0.0}.IsValid(&why));
  CHECK_FALSE(ChessboardOptions{.inner_columns = 9, .inner_rows = 6, .square_size = std::nan("")}.IsValid(&why));
}

TEST_CASE("Chessboard calibration leaves out duplicate views and needs 5 distinct ones", "[adapters][vision]") {
  TempDir dir;
  const ChessboardOptions options{.inner_columns = 9, .inner_rows = 6, .square_size = 0.025};
  // Six copies of one view: a "calibration" with a tiny RMS and no meaning.
  std::filesystem::create_directory(dir / "same");
  testing::WriteChessboardViews(dir / "same", options, 2);
  for (int i = 0; i < 6; ++i) {
    std::filesystem::copy_file(dir / "same" / "view1.png", dir / "same" / ("copy" + std::to_string(i) + ".png"));
  }
  std::filesystem::remove(dir / "same" / "view1.png");
  std::filesystem::remove(dir / "same" / "view0.png");
  CHECK_THAT(MessageOf<SensorConfigError>([&] { CalibrateCamera((dir / "same").string(), options); }),
             Contains("found in 6 of 6 images, 1 distinct views") && Contains("copy5.png (as copy0.png)") &&
                 Contains("at least 5 distinct views"));

  // Ten distinct views and two copies: the copies are left out and named.
  std::filesystem::create_directory(dir / "mixed");
  testing::WriteChessboardViews(dir / "mixed", options, 10);
  std::filesystem::copy_file(dir / "mixed" / "view3.png", dir / "mixed" / "view3_again.png");
  std::filesystem::copy_file(dir / "mixed" / "view7.png", dir / "mixed" / "view7_again.png");
  const CalibrationResult result = CalibrateCamera((dir / "mixed").string(), options);
  CHECK(result.images_used == 10);
  CHECK(result.duplicates ==
        std::vector<std::string>{"view3_again.png (as view3.png)", "view7_again.png (as view7.png)"});
  CHECK_THAT(result.Report(), Contains("left out as duplicate views 2: view3_again.png (as view3.png)"));
  CHECK(result.intrinsics.fx == Approx(605.0).epsilon(0.002));
}

TEST_CASE("Chessboard calibration names an image over OpenCV's pixel limit", "[adapters][vision]") {
  TempDir dir;
  testing::WritePngHeaderOnly(dir / "a_bomb.png", 60000, 60000);
  CHECK_THAT(MessageOf<SensorConfigError>([&] { CalibrateCamera(dir.path().string(), ChessboardOptions{}); }),
             Contains("a_bomb.png") && Contains("CV_IO_MAX_IMAGE_PIXELS"));
}

TEST_CASE("Chessboard calibration recovers the intrinsics of rendered views", "[adapters][vision]") {
  TempDir dir;
  const ChessboardOptions options{.inner_columns = 9, .inner_rows = 6, .square_size = 0.025};
  const double fx = 605.0;
  const double fy = 598.0;
  const double cx = 324.5;
  const double cy = 236.0;
  // The views WriteChessboardViews renders, at these intrinsics.
  testing::WriteChessboardViews(dir.path(), options);
  cv::imwrite((dir / "zz_blank.png").string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));

  const CalibrationResult result = CalibrateCamera(dir.path().string(), options);
  INFO(result.Report());
  CHECK(result.images_used == 10);
  CHECK(result.rejected == std::vector<std::string>{"zz_blank.png"});
  CHECK(result.intrinsics.width == 640);
  CHECK(result.intrinsics.height == 480);
  // Stated tolerance: 0.2 % of the focal lengths, 1 px for the principal point.
  CHECK(result.intrinsics.fx == Approx(fx).epsilon(0.002));
  CHECK(result.intrinsics.fy == Approx(fy).epsilon(0.002));
  CHECK(result.intrinsics.cx == Approx(cx).margin(1.0));
  CHECK(result.intrinsics.cy == Approx(cy).margin(1.0));
  CHECK(result.rms_reprojection_error < 0.2);
  CHECK(result.intrinsics.distortion.size() == 5);
  CHECK_THAT(result.Report(), Contains("zz_blank.png"));
  // Every line of the report ends, so what a caller prints next starts a line.
  CHECK_THAT(result.Report(), Contains("over 10 images\nno chessboard found in 1: zz_blank.png\n"));
  CHECK(result.Report().back() == '\n');
  CHECK(result.duplicates.empty());

  // The result saves and loads as a calibration file.
  SaveCameraCalibration((dir / "out.yaml").string(), result.intrinsics, result.rms_reprojection_error);
  CHECK(LoadCameraCalibration((dir / "out.yaml").string()).fx == result.intrinsics.fx);
}

TEST_CASE("Chessboard calibration refuses too few boards and mixed sizes", "[adapters][vision]") {
  TempDir dir;
  const ChessboardOptions options;
  for (int i = 0; i < 3; ++i) {
    cv::imwrite((dir / ("a" + std::to_string(i) + ".png")).string(), cv::Mat(480, 640, CV_8UC1, cv::Scalar(128)));
  }
  CHECK_THAT(MessageOf<SensorConfigError>([&] { CalibrateCamera(dir.path().string(), options); }),
             Contains("found in 0 of 3 images") && Contains("at least 5"));
  cv::imwrite((dir / "b.png").string(), cv::Mat(240, 320, CV_8UC1, cv::Scalar(128)));
  CHECK_THAT(MessageOf<SensorConfigError>([&] { CalibrateCamera(dir.path().string(), options); }),
             Contains("b.png") && Contains("320x240"));
  CHECK_THAT(MessageOf<SensorConfigError>([&] { CalibrateCamera((dir / "none").string(), options); }),
             Contains("none") && Contains("does not exist"));
  CHECK_THAT(MessageOf<InvalidArgument>([&] { CalibrateCamera(dir.path().string(), ChessboardOptions{1, 6, 0.02}); }),
             Contains("1x6"));
}

// ----------------------------------------------------------- sensor config --

// A complete configuration file with every field.
const char* const kFullConfig = R"({
  "camera": {"uri": "v4l2:/dev/video0", "width": 640, "height": 480, "fps": 30, "fourcc": "MJPG",
             "images_fps": 15, "paced": true},
  "calibration": "camera.yaml",
  "static_tag": {"id": 3, "size": 0.06},
  "moving_tag": {"id": 7, "size": 0.05},
  "measure": "rotation",
  "axis": [0, 3, 4],
  "threshold": 0.4363,
  "window": 7,
  "grace_seconds": 1.5,
  "stop_margin": 0.02,
  "sample_every_steps": 4,
  "max_frame_age_seconds": 0.25,
  "pose_method": "apriltag",
  "detector": {"quad_decimate": 2, "quad_sigma": 0.8, "refine_edges": false, "max_hamming": 1,
               "min_decision_margin": 35},
  "max_tag_distance": 1.2,
  "max_reprojection_error": 1.5,
  "detection_threads": 3
})";

TEST_CASE("A sensor config file sets every field, the calibration relative to its folder", "[adapters][vision]") {
  TempDir dir;
  std::filesystem::create_directory(dir / "cell");
  SaveCameraCalibration((dir / "cell" / "camera.yaml").string(), SomeIntrinsics(), -1);
  WriteText(dir / "cell" / "sensor.json", kFullConfig);
  const AprilTagSensorConfig config = LoadSensorConfig((dir / "cell" / "sensor.json").string());
  CHECK(config.camera.uri == "v4l2:/dev/video0");
  CHECK(config.camera.width == 640);
  CHECK(config.camera.height == 480);
  CHECK(config.camera.fps == 30.0);
  CHECK(config.camera.fourcc == "MJPG");
  CHECK(config.camera.images_fps == 15.0);
  CHECK(config.camera.paced);
  CHECK(config.intrinsics.fx == SomeIntrinsics().fx);
  CHECK(config.intrinsics.distortion == SomeIntrinsics().distortion);
  CHECK(config.static_tag.id == 3);
  CHECK(config.static_tag.size == 0.06);
  CHECK(config.moving_tag.id == 7);
  CHECK(config.moving_tag.size == 0.05);
  CHECK(config.measure == ProgressMeasure::kRotation);
  CHECK(config.axis.x() == 0.0);
  CHECK(config.axis.y() == Approx(0.6));
  CHECK(config.axis.z() == Approx(0.8));
  CHECK(config.success_threshold == 0.4363);
  CHECK(config.window == 7);
  CHECK(config.grace_seconds == 1.5);
  CHECK(config.stop_margin == 0.02);
  CHECK(config.sample_every_steps == 4);
  CHECK(config.max_frame_age_seconds == 0.25);
  CHECK(config.pose_method == PoseMethod::kAprilTag);
  CHECK(config.detector.quad_decimate == 2.0);
  CHECK(config.detector.quad_sigma == 0.8);
  CHECK_FALSE(config.detector.refine_edges);
  CHECK(config.detector.max_hamming == 1);
  CHECK(config.detector.min_decision_margin == 35.0);
  CHECK(config.max_tag_distance == 1.2);
  CHECK(config.max_reprojection_error == 1.5);
  CHECK(config.detection_threads == 3);
  CHECK(config.progress_unit() == "rad");
}

TEST_CASE("A minimal sensor config keeps the defaults; one for rendered frames needs no calibration", "[adapters][vision]") {
  TempDir dir;
  WriteText(dir / "sim.json",
            R"({"static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06},
                "measure": "displacement", "axis": [-1, 0, 0], "threshold": 0.2})");
  const AprilTagSensorConfig config = LoadSensorConfig((dir / "sim.json").string());
  const AprilTagSensorConfig defaults;
  CHECK(config.camera.uri.empty());
  CHECK(config.axis == Eigen::Vector3d(-1, 0, 0));
  CHECK(config.measure == ProgressMeasure::kDisplacement);
  CHECK(config.window == defaults.window);
  CHECK(config.pose_method == defaults.pose_method);
  CHECK(config.detection_threads == defaults.detection_threads);
  CHECK(config.progress_unit() == "m");
  CHECK(config.stop_margin == Approx(0.01));  // 5 % of the threshold
}

TEST_CASE("Sensor config errors name the file and the field", "[adapters][vision]") {
  TempDir dir;
  SaveCameraCalibration((dir / "camera.yaml").string(), SomeIntrinsics(), -1);
  const std::string tags = R"("static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06})";
  const std::string rest = R"("measure": "displacement", "axis": [1, 0, 0], "threshold": 0.2)";
  const auto message = [&](const std::string& text) {
    WriteText(dir / "s.json", text);
    return MessageOf<SensorConfigError>([&] { LoadSensorConfig((dir / "s.json").string()); });
  };
  const std::string file = (dir / "s.json").string();
  CHECK_THAT(MessageOf<SensorConfigError>([&] { LoadSensorConfig((dir / "none.json").string()); }),
             Contains("none.json") && Contains("does not exist"));
  CHECK_THAT(message("{\"threshold\": "), Contains(file) && Contains("not valid JSON"));
  CHECK_THAT(message("[1, 2]"), Contains(file) && Contains("JSON object"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"treshold\": 0.3}"),
             Contains(file) && Contains("treshold: unknown key"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"detector\": {\"quad_decimat\": 2}}"),
             Contains("detector.quad_decimat: unknown key"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"camera\": {\"uri\": \"images:x\", \"fsp\": 30}, \"calibration\": \"camera.yaml\"}"),
             Contains("camera.fsp: unknown key"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"window\": 2.5}"), Contains("window: must be an integer"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"grace_seconds\": \"2\"}"), Contains("grace_seconds: must be a number"));
  CHECK_THAT(message("{" + tags + R"(, "measure": "displacement", "axis": [0, 0, 0], "threshold": 0.2})"),
             Contains("axis: must not be zero"));
  CHECK_THAT(message("{" + tags + R"(, "measure": "displacement", "axis": [1, 0], "threshold": 0.2})"),
             Contains("axis: must be an array of 3 numbers"));
  CHECK_THAT(message("{" + tags + R"(, "measure": "displacement", "axis": [1, "y", 0], "threshold": 0.2})"),
             Contains("axis[1]: must be a number"));
  CHECK_THAT(message("{" + tags + R"(, "measure": "twist", "axis": [1, 0, 0], "threshold": 0.2})"),
             Contains("measure: must be \"displacement\" or \"rotation\""));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"pose_method\": \"pnp\"}"), Contains("pose_method: must be"));
  CHECK_THAT(message("{" + tags + R"(, "measure": "displacement", "axis": [1, 0, 0]})"), Contains("threshold: is missing"));
  CHECK_THAT(message(R"({"moving_tag": {"id": 1, "size": 0.06}, )" + rest + "}"), Contains("static_tag: is missing"));
  CHECK_THAT(message(R"({"static_tag": {"id": 600, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06}, )" + rest + "}"),
             Contains("static_tag.id: must be a tag36h11 id"));
  CHECK_THAT(message(R"({"static_tag": {"id": 0, "size": 0}, "moving_tag": {"id": 1, "size": 0.06}, )" + rest + "}"),
             Contains("static_tag.size: must be > 0"));
  CHECK_THAT(message(R"({"static_tag": {"id": 1, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06}, )" + rest + "}"),
             Contains("moving_tag.id: must differ"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"camera\": {\"uri\": \"v4l2:0\"}}"),
             Contains("calibration: is missing"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"camera\": {\"width\": 640}, \"calibration\": \"camera.yaml\"}"),
             Contains("camera.uri: is missing"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"calibration\": \"missing.yaml\"}"),
             Contains("missing.yaml") && Contains("does not exist"));
  // A value the config's own check refuses is reported with the file.
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"window\": 0}"), Contains(file) && Contains("window"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"stop_margin\": -0.01}"), Contains(file) && Contains("stop_margin"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"detection_threads\": 0}"), Contains(file) && Contains("detection_threads"));
  // Typos that would allocate, wait or succeed without end are refused.
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"window\": 1000000}"),
             Contains(file) && Contains("window must be in [1, 1000]"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"grace_seconds\": 1e10}"), Contains("grace_seconds must be in (0, 3600]"));
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"grace_seconds\": 0}"), Contains("grace_seconds must be in (0, 3600]"));
  CHECK_THAT(message("{" + tags + R"(, "measure": "displacement", "axis": [1, 0, 0], "threshold": -0.18})"),
             Contains("success_threshold must be finite and > 0"));
  // Numbers beyond what the fields hold are named as typed.
  CHECK_THAT(message(R"({"static_tag": {"id": 18446744073709551615, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06}, )" +
                     rest + "}"),
             Contains("static_tag.id: is out of range: 18446744073709551615"));
  CHECK_THAT(message("{" + tags + R"(, "measure": "displacement", "axis": [1, 0, 0], "threshold": 1e999})"),
             Contains(file) && Contains("not valid JSON") && Contains("1e999"));
  // A key given twice is refused, not silently resolved.
  CHECK_THAT(message("{" + tags + ", " + rest + ", \"threshold\": 0.3}"),
             Contains(file) && Contains("threshold: is given more than once"));
}

TEST_CASE("A sensor config's recording path is relative to the config file's folder", "[adapters][vision]") {
  TempDir dir;
  std::filesystem::create_directories(dir / "cell");
  SaveCameraCalibration((dir / "cell" / "camera.yaml").string(), SomeIntrinsics(), -1);
  WriteText(dir / "cell" / "sensor.json",
            R"({"camera": {"uri": "images:frames"}, "calibration": "camera.yaml",
                "static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06},
                "measure": "displacement", "axis": [1, 0, 0], "threshold": 0.2})");
  const AprilTagSensorConfig config = LoadSensorConfig((dir / "cell" / "sensor.json").string());
  CHECK(config.camera.uri == "images:" + (dir / "cell" / "frames").string());
  WriteText(dir / "cell" / "video.json",
            R"({"camera": {"uri": "video:/data/run.avi"}, "calibration": "camera.yaml",
                "static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06},
                "measure": "displacement", "axis": [1, 0, 0], "threshold": 0.2})");
  CHECK(LoadSensorConfig((dir / "cell" / "video.json").string()).camera.uri == "video:/data/run.avi");
}

}  // namespace
}  // namespace boptgmm
