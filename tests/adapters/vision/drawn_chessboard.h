#pragma once
// Chessboard views for the calibration tests, drawn with OpenCV: a board of
// ChessboardOptions seen by a pinhole camera at a known pose, and a set of
// views at known intrinsics written as a folder of images; a PNG whose
// header claims more pixels than OpenCV decodes.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "boptgmm/adapters/vision/sensor_tools.h"

namespace boptgmm::testing {

// Renders a chessboard of `options` seen by the pinhole camera `k` (no
// distortion) from rotation `R_camera_board` and the board centre at
// `p_camera_centre`: the board is warped at twice the resolution by its
// plane's homography and averaged down, which antialiases its edges.
inline cv::Mat RenderChessboard(const ChessboardOptions& options, const cv::Matx33d& k, const cv::Matx33d& R_camera_board,
                         const cv::Vec3d& p_camera_centre, cv::Size size) {
  const int px = 80;  // texture pixels per square
  const int squares_x = options.inner_columns + 1;
  const int squares_y = options.inner_rows + 1;
  cv::Mat texture(px * (squares_y + 2), px * (squares_x + 2), CV_8UC1, cv::Scalar(255));
  for (int r = 0; r < squares_y; ++r) {
    for (int c = 0; c < squares_x; ++c) {
      if ((r + c) % 2 == 0) texture(cv::Rect(px * (c + 1), px * (r + 1), px, px)).setTo(cv::Scalar(0));
    }
  }
  // Board (X, Y in m, inner corner (0, 0) at the origin) → texture pixel
  // centres: the first inner corner is the edge between texture pixels
  // 2px − 1 and 2px.
  const double s = options.square_size;
  const cv::Matx33d board_to_texture(px / s, 0, 2 * px - 0.5, 0, px / s, 2 * px - 0.5, 0, 0, 1);
  const cv::Vec3d centre(0.5 * s * (options.inner_columns - 1), 0.5 * s * (options.inner_rows - 1), 0.0);
  const cv::Vec3d t = p_camera_centre - R_camera_board * centre;
  const cv::Matx33d board_to_camera(R_camera_board(0, 0), R_camera_board(0, 1), t[0], R_camera_board(1, 0),
                                    R_camera_board(1, 1), t[1], R_camera_board(2, 0), R_camera_board(2, 1), t[2]);
  // Twice the resolution: x2 = 2x + 0.5 in pixel-centre coordinates.
  const cv::Matx33d upscale(2, 0, 0.5, 0, 2, 0.5, 0, 0, 1);
  const cv::Matx33d H = upscale * k * board_to_camera * board_to_texture.inv();
  cv::Mat big;
  cv::warpPerspective(texture, big, cv::Mat(H), cv::Size(2 * size.width, 2 * size.height), cv::INTER_LINEAR,
                      cv::BORDER_CONSTANT, cv::Scalar(140));
  cv::Mat image;
  cv::resize(big, image, size, 0, 0, cv::INTER_AREA);
  return image;
}

inline cv::Matx33d Rotation(double rx_degrees, double ry_degrees, double rz_degrees) {
  cv::Matx33d R;
  cv::Rodrigues(cv::Vec3d(0, 0, rz_degrees * CV_PI / 180), R);
  cv::Matx33d Rx;
  cv::Rodrigues(cv::Vec3d(rx_degrees * CV_PI / 180, 0, 0), Rx);
  cv::Matx33d Ry;
  cv::Rodrigues(cv::Vec3d(0, ry_degrees * CV_PI / 180, 0), Ry);
  return Rx * Ry * R;
}

// Writes `count` (at most 10) 640 x 480 views of `options`' board, seen at
// fx 605, fy 598, cx 324.5, cy 236 from distinct poses, as view<i>.png in
// `folder`.
inline void WriteChessboardViews(const std::filesystem::path& folder, const ChessboardOptions& options,
                                 int count = 10) {
  const cv::Matx33d k(605.0, 0, 324.5, 0, 598.0, 236.0, 0, 0, 1);
  struct View {
    double rx, ry, rz;
    cv::Vec3d p;
  };
  const std::vector<View> views = {
      {0, 0, 0, {0, 0, 0.55}},          {28, 0, 5, {0.01, 0, 0.6}},      {-28, 0, -5, {0, 0.02, 0.6}},
      {0, 28, 0, {-0.02, 0, 0.6}},      {0, -28, 10, {0.02, 0.01, 0.6}}, {20, 20, 0, {0.05, 0.03, 0.65}},
      {-20, 15, -10, {-0.05, 0.02, 0.5}}, {15, -20, 15, {0.04, -0.04, 0.65}}, {-15, -25, 0, {-0.04, -0.03, 0.6}},
      {30, 10, -15, {0, 0.05, 0.7}},
  };
  for (int i = 0; i < count && i < static_cast<int>(views.size()); ++i) {
    const View& v = views[static_cast<std::size_t>(i)];
    const cv::Mat image = RenderChessboard(options, k, Rotation(v.rx, v.ry, v.rz), v.p, cv::Size(640, 480));
    cv::imwrite((folder / ("view" + std::to_string(i) + ".png")).string(), image);
  }
}

// A PNG of only a signature, a header claiming `width` x `height` 8-bit grey
// pixels, an empty data chunk and an end chunk, with correct CRCs (`bad_crc` spoils the header's).
inline void WritePngHeaderOnly(const std::filesystem::path& path, std::uint32_t width, std::uint32_t height,
                        bool bad_crc = false) {
  const auto crc32 = [](const std::string& bytes) {
    std::uint32_t crc = 0xFFFFFFFFU;
    for (unsigned char b : bytes) {
      crc ^= b;
      for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320U & (0U - (crc & 1U)));
    }
    return crc ^ 0xFFFFFFFFU;
  };
  const auto be32 = [](std::uint32_t v) {
    return std::string{static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                       static_cast<char>(v)};
  };
  const auto chunk = [&](const std::string& type, const std::string& data, bool spoil) {
    return be32(static_cast<std::uint32_t>(data.size())) + type + data + be32(crc32(type + data) ^ (spoil ? 1U : 0U));
  };
  const std::string ihdr = be32(width) + be32(height) + std::string{8, 0, 0, 0, 0};
  std::ofstream out(path, std::ios::binary);
  out << std::string("\x89PNG\r\n\x1a\n", 8) << chunk("IHDR", ihdr, bad_crc) << chunk("IDAT", "", false)
      << chunk("IEND", "", false);
}

}  // namespace boptgmm::testing
