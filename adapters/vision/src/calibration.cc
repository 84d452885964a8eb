// Camera calibration files (the YAML OpenCV's calibration sample and ROS's
// camera_calibration write) and calibration from chessboard images.

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "vision_io.h"

namespace boptgmm {
namespace {

std::string Precise(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

// A matrix node as either writer spells it: OpenCV's `!!opencv-matrix`
// (rows, cols, dt, data) or ROS's plain map (rows, cols, data). Returns the
// numbers row by row.
std::vector<double> ReadMatrix(const cv::FileNode& node, const std::string& file, const std::string& field,
                               int* rows, int* cols) {
  const auto fail = [&](const std::string& why) {
    return SensorConfigError("calibration file '" + file + "': " + field + " " + why);
  };
  if (node.empty() || node.isNone()) throw fail("is missing");
  if (!node.isMap()) throw fail("is not a matrix (a map with rows, cols and data)");
  const cv::FileNode rows_node = node["rows"];
  const cv::FileNode cols_node = node["cols"];
  const cv::FileNode data = node["data"];
  if (!rows_node.isInt() || !cols_node.isInt()) throw fail("needs integer rows and cols");
  if (!data.isSeq()) throw fail("needs a data sequence");
  *rows = static_cast<int>(rows_node);
  *cols = static_cast<int>(cols_node);
  if (*rows < 0 || *cols < 0 || static_cast<std::size_t>(*rows) * static_cast<std::size_t>(*cols) != data.size()) {
    throw fail("is " + std::to_string(*rows) + "x" + std::to_string(*cols) + " but holds " +
               std::to_string(data.size()) + " numbers");
  }
  std::vector<double> values;
  values.reserve(data.size());
  for (std::size_t i = 0; i < data.size(); ++i) {
    const cv::FileNode item = data[static_cast<int>(i)];
    if (!item.isReal() && !item.isInt()) throw fail("data[" + std::to_string(i) + "] is not a number");
    const double value = static_cast<double>(item);
    if (!std::isfinite(value)) throw fail("data[" + std::to_string(i) + "] is " + Precise(value));
    values.push_back(value);
  }
  return values;
}

// Largest image_width or image_height read: far above any camera, far below
// where width × height would overflow.
constexpr int kMaxImageSide = 100000;

int ReadPositiveInt(const cv::FileNode& node, const std::string& file, const std::string& field) {
  if (node.empty() || node.isNone()) {
    throw SensorConfigError("calibration file '" + file + "': " + field + " is missing");
  }
  if (!node.isInt() || static_cast<int>(node) <= 0 || static_cast<int>(node) > kMaxImageSide) {
    throw SensorConfigError("calibration file '" + file + "': " + field + " must be an integer in [1, " +
                            std::to_string(kMaxImageSide) + "]");
  }
  return static_cast<int>(node);
}

bool IsWordChar(char c) { return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_'; }

// The end of a real's tail from `i` on: its digits, '.', and an exponent.
std::size_t SkipRealTail(const std::string& text, std::size_t i) {
  while (i < text.size()) {
    const char c = text[i];
    const bool exponent_sign = (c == '+' || c == '-') && (text[i - 1] == 'e' || text[i - 1] == 'E');
    if (std::isdigit(static_cast<unsigned char>(c)) == 0 && c != '.' && c != 'e' && c != 'E' && !exponent_sign) break;
    ++i;
  }
  return i;
}

// FileStorage reads an integer with strtol and keeps it as an int, so
// 4294967936 arrives as 640 with nothing to tell. The text is checked
// instead: every integer literal outside quotes and comments must fit an
// int. The error names the key before it (a YAML or JSON key, or an XML
// tag) and the line.
void CheckIntegersFitInt(const std::string& text, const std::string& file) {
  std::string key = "(no key)";
  int line = 1;
  std::size_t i = 0;
  const auto next_non_space = [&](std::size_t from) {
    while (from < text.size() && (text[from] == ' ' || text[from] == '\t')) ++from;
    return from < text.size() ? text[from] : '\0';
  };
  while (i < text.size()) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      ++i;
    } else if (c == '#') {
      while (i < text.size() && text[i] != '\n') ++i;
    } else if (c == '"' || c == '\'') {
      const std::size_t close = text.find(c, i + 1);
      const std::size_t end = close == std::string::npos ? text.size() : close;
      const std::string quoted = text.substr(i + 1, end - i - 1);
      line += static_cast<int>(std::count(quoted.begin(), quoted.end(), '\n'));
      i = end == text.size() ? end : end + 1;
      if (next_non_space(i) == ':') key = quoted;
    } else if (c == '<' && i + 1 < text.size() && IsWordChar(text[i + 1])) {
      std::size_t end = i + 1;
      while (end < text.size() && IsWordChar(text[end])) ++end;
      key = text.substr(i + 1, end - i - 1);
      i = end;
    } else if (std::isdigit(static_cast<unsigned char>(c)) != 0 ||
               ((c == '-' || c == '+') && i + 1 < text.size() &&
                std::isdigit(static_cast<unsigned char>(text[i + 1])) != 0)) {
      std::size_t end = i + 1;
      while (end < text.size() && IsWordChar(text[end])) ++end;
      const bool real = end < text.size() && (text[end] == '.' || text[end] == 'e' || text[end] == 'E');
      const std::string literal = text.substr(i, end - i);
      // A real's fraction and exponent are not integers of their own.
      if (real) end = SkipRealTail(text, end);
      const bool digits_only = std::all_of(literal.begin() + (c == '-' || c == '+' ? 1 : 0), literal.end(),
                                           [](char d) { return std::isdigit(static_cast<unsigned char>(d)) != 0; });
      if (!real && digits_only) {
        errno = 0;
        const long long value = std::strtoll(literal.c_str(), nullptr, 10);
        if (errno == ERANGE || value < INT_MIN || value > INT_MAX) {
          throw SensorConfigError("calibration file '" + file + "': " + key + " (line " + std::to_string(line) +
                                  ") is " + literal + ", which does not fit an integer in [" +
                                  std::to_string(INT_MIN) + ", " + std::to_string(INT_MAX) + "]");
        }
      }
      i = end;
    } else if (c == '.' && i + 1 < text.size() && std::isdigit(static_cast<unsigned char>(text[i + 1])) != 0) {
      i = SkipRealTail(text, i);
    } else if (IsWordChar(c)) {
      std::size_t end = i;
      while (end < text.size() && (IsWordChar(text[end]) || text[end] == '-')) ++end;
      if (next_non_space(end) == ':') key = text.substr(i, end - i);
      i = end;
    } else {
      ++i;
    }
  }
}

}  // namespace

CameraIntrinsics LoadCameraCalibration(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw SensorConfigError("calibration file '" + path + "' does not exist or is not a file");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  if (!in.good() && !in.eof()) throw SensorConfigError("calibration file '" + path + "' cannot be read");
  std::string contents = text.str();
  // Before the directive below is added, so the lines named are the file's.
  CheckIntegersFitInt(contents, path);
  // ROS writes the YAML without OpenCV's "%YAML:1.0" directive, which
  // FileStorage needs to tell YAML from XML and JSON.
  const bool xml_or_json = contents.find_first_not_of(" \t\r\n") != std::string::npos &&
                           (contents[contents.find_first_not_of(" \t\r\n")] == '<' ||
                            contents[contents.find_first_not_of(" \t\r\n")] == '{');
  if (contents.rfind("%YAML", 0) != 0 && !xml_or_json) contents = "%YAML:1.0\n" + contents;

  cv::FileStorage storage;
  try {
    storage.open(contents, cv::FileStorage::READ | cv::FileStorage::MEMORY);
  } catch (const cv::Exception& e) {
    throw SensorConfigError("calibration file '" + path + "' is not valid YAML: " + e.msg);
  }
  if (!storage.isOpened()) throw SensorConfigError("calibration file '" + path + "' is not valid YAML");

  CameraIntrinsics intrinsics;
  try {
    const cv::FileNode root = storage.root();
    if (!root.isMap()) throw SensorConfigError("calibration file '" + path + "' is not a YAML map");
    intrinsics.width = ReadPositiveInt(root["image_width"], path, "image_width");
    intrinsics.height = ReadPositiveInt(root["image_height"], path, "image_height");

    int rows = 0;
    int cols = 0;
    const std::vector<double> k = ReadMatrix(root["camera_matrix"], path, "camera_matrix", &rows, &cols);
    if (rows != 3 || cols != 3) {
      throw SensorConfigError("calibration file '" + path + "': camera_matrix must be 3x3, got " +
                              std::to_string(rows) + "x" + std::to_string(cols));
    }
    if (k[1] != 0.0 || k[3] != 0.0 || k[6] != 0.0 || k[7] != 0.0 || k[8] != 1.0) {
      throw SensorConfigError("calibration file '" + path +
                              "': camera_matrix must be [fx 0 cx; 0 fy cy; 0 0 1] (no skew)");
    }
    intrinsics.fx = k[0];
    intrinsics.cx = k[2];
    intrinsics.fy = k[4];
    intrinsics.cy = k[5];

    const cv::FileNode distortion = root["distortion_coefficients"];
    if (!distortion.empty() && !distortion.isNone()) {
      intrinsics.distortion = ReadMatrix(distortion, path, "distortion_coefficients", &rows, &cols);
      if (rows != 1 && cols != 1 && !intrinsics.distortion.empty()) {
        throw SensorConfigError("calibration file '" + path + "': distortion_coefficients must be 1xN or Nx1, got " +
                                std::to_string(rows) + "x" + std::to_string(cols));
      }
    }
  } catch (const cv::Exception& e) {
    throw SensorConfigError("calibration file '" + path + "' cannot be parsed: " + e.msg);
  }
  std::string why;
  if (!intrinsics.IsValid(&why)) throw SensorConfigError("calibration file '" + path + "': " + why);
  return intrinsics;
}

void SaveCameraCalibration(const std::string& path, const CameraIntrinsics& intrinsics,
                           double rms_reprojection_error) {
  std::string why;
  if (!intrinsics.IsValid(&why)) {
    throw InvalidArgument("SaveCameraCalibration('" + path + "'): invalid intrinsics: " + why);
  }
  std::string contents;
  try {
    cv::FileStorage storage(".yaml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY);
    storage << "image_width" << intrinsics.width << "image_height" << intrinsics.height;
    const cv::Mat k = (cv::Mat_<double>(3, 3) << intrinsics.fx, 0.0, intrinsics.cx, 0.0, intrinsics.fy,
                       intrinsics.cy, 0.0, 0.0, 1.0);
    storage << "camera_matrix" << k;
    // No distortion is written as five zeros: some readers refuse an empty
    // matrix, and zeros mean the same.
    std::vector<double> d = intrinsics.distortion;
    if (d.empty()) d.assign(5, 0.0);
    storage << "distortion_coefficients" << cv::Mat(d, true).reshape(1, 1);
    if (rms_reprojection_error >= 0.0) storage << "avg_reprojection_error" << rms_reprojection_error;
    contents = storage.releaseAndGetString();
  } catch (const cv::Exception& e) {
    throw SensorConfigError("calibration file '" + path + "' cannot be written: " + e.msg);
  }
  try {
    WriteFileAtomically(path, contents);
  } catch (const FileWriteError& e) {
    throw SensorConfigError(std::string("calibration file: ") + e.what());
  }
}

bool ChessboardOptions::IsValid(std::string* error) const {
  const auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (inner_columns < kMinInnerCorners || inner_rows < kMinInnerCorners || inner_columns > kMaxInnerCorners ||
      inner_rows > kMaxInnerCorners) {
    return fail("the chessboard needs " + std::to_string(kMinInnerCorners) + " to " +
                std::to_string(kMaxInnerCorners) + " inner corners per row and per column, got " +
                std::to_string(inner_columns) + "x" + std::to_string(inner_rows));
  }
  if (!(square_size > 0.0) || !(square_size <= kMaxSquareSize)) {
    return fail("square_size must be > 0 and <= " + Precise(kMaxSquareSize) + " m, got " + Precise(square_size));
  }
  return true;
}

std::string CalibrationResult::Report() const {
  std::ostringstream out;
  out << std::fixed << std::setprecision(3);
  out << "image " << intrinsics.width << "x" << intrinsics.height << "\n";
  out << "fx " << intrinsics.fx << "  fy " << intrinsics.fy << "  cx " << intrinsics.cx << "  cy "
      << intrinsics.cy << " (pixels)\n";
  out << std::setprecision(6) << "distortion (k1 k2 p1 p2 k3)";
  for (double d : intrinsics.distortion) out << " " << d;
  out << "\n" << std::setprecision(3) << "RMS reprojection error " << rms_reprojection_error << " px over "
      << images_used << " images\n";
  if (!rejected.empty()) {
    out << "no chessboard found in " << rejected.size() << ":";
    for (const std::string& name : rejected) out << " " << name;
    out << "\n";
  }
  if (!duplicates.empty()) {
    out << "left out as duplicate views " << duplicates.size() << ":";
    for (const std::string& name : duplicates) out << " " << name;
    out << "\n";
  }
  return out.str();
}

namespace {

// The mean distance (pixels) between two views' corresponding corners.
double MeanCornerDistance(const std::vector<cv::Point2f>& a, const std::vector<cv::Point2f>& b) {
  double sum = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) sum += std::hypot(a[i].x - b[i].x, a[i].y - b[i].y);
  return sum / static_cast<double>(a.size());
}

}  // namespace

CalibrationResult CalibrateCamera(const std::string& folder, const ChessboardOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InvalidArgument("CalibrateCamera: " + why);
  std::vector<std::filesystem::path> files;
  try {
    files = vision::ListImageFiles(folder);
  } catch (const SensorUnavailable& e) {
    throw SensorConfigError(e.what());
  }
  const cv::Size pattern(options.inner_columns, options.inner_rows);
  std::vector<cv::Point3f> board;
  for (int r = 0; r < options.inner_rows; ++r) {
    for (int c = 0; c < options.inner_columns; ++c) {
      board.emplace_back(static_cast<float>(c * options.square_size), static_cast<float>(r * options.square_size),
                         0.0F);
    }
  }

  CalibrationResult result;
  std::vector<std::vector<cv::Point3f>> object_points;
  std::vector<std::vector<cv::Point2f>> image_points;
  std::vector<std::string> used_files;
  cv::Size size;
  std::string first_file;
  for (const std::filesystem::path& file : files) {
    cv::Mat image;
    if (const std::string why_not = vision::ReadGrayImage(file, &image); !why_not.empty()) {
      throw SensorConfigError("calibration image '" + file.string() + "' " + why_not);
    }
    if (size.area() == 0) {
      size = image.size();
      first_file = file.filename().string();
    } else if (image.size() != size) {
      throw SensorConfigError("calibration image '" + file.string() + "' is " + std::to_string(image.cols) + "x" +
                              std::to_string(image.rows) + ", but '" + first_file + "' is " +
                              std::to_string(size.width) + "x" + std::to_string(size.height));
    }
    std::vector<cv::Point2f> corners;
    if (!cv::findChessboardCorners(image, pattern, corners,
                                   cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE)) {
      result.rejected.push_back(file.filename().string());
      continue;
    }
    cv::cornerSubPix(image, corners, cv::Size(11, 11), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 50, 1e-4));
    // The same pose twice adds no constraint, only weight: keep the first.
    const auto same = std::find_if(image_points.begin(), image_points.end(), [&](const auto& earlier) {
      return MeanCornerDistance(earlier, corners) < CalibrationResult::kDuplicateViewPixels;
    });
    if (same != image_points.end()) {
      result.duplicates.push_back(file.filename().string() + " (as " +
                                  used_files[static_cast<std::size_t>(same - image_points.begin())] + ")");
      continue;
    }
    image_points.push_back(std::move(corners));
    object_points.push_back(board);
    used_files.push_back(file.filename().string());
  }
  result.images_used = static_cast<int>(image_points.size());
  if (result.images_used < CalibrationResult::kMinDistinctViews) {
    const int found = result.images_used + static_cast<int>(result.duplicates.size());
    std::string message = "calibration folder '" + folder + "': the " + std::to_string(options.inner_columns) +
                          "x" + std::to_string(options.inner_rows) + " chessboard was found in " +
                          std::to_string(found) + " of " + std::to_string(files.size()) + " images";
    if (!result.duplicates.empty()) {
      message += ", " + std::to_string(result.images_used) + " distinct views (corners moved by < " +
                 Precise(CalibrationResult::kDuplicateViewPixels) + " px mean in";
      for (const std::string& duplicate : result.duplicates) message += " " + duplicate;
      message += ")";
    }
    throw SensorConfigError(message + "; at least " + std::to_string(CalibrationResult::kMinDistinctViews) +
                            " distinct views are needed");
  }
  cv::Mat k;
  cv::Mat d;
  std::vector<cv::Mat> rvecs;
  std::vector<cv::Mat> tvecs;
  result.rms_reprojection_error = cv::calibrateCamera(object_points, image_points, size, k, d, rvecs, tvecs);
  result.intrinsics.width = size.width;
  result.intrinsics.height = size.height;
  result.intrinsics.fx = k.at<double>(0, 0);
  result.intrinsics.fy = k.at<double>(1, 1);
  result.intrinsics.cx = k.at<double>(0, 2);
  result.intrinsics.cy = k.at<double>(1, 2);
  result.intrinsics.distortion.assign(d.begin<double>(), d.end<double>());
  if (!result.intrinsics.IsValid(&why)) {
    throw SensorConfigError("calibration folder '" + folder + "': the calibration is implausible: " + why);
  }
  return result;
}

}  // namespace boptgmm
