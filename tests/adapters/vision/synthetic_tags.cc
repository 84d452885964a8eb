#include "synthetic_tags.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <random>
#include <vector>

#include <Eigen/Geometry>

#include "boptgmm/adapters/vision/apriltag_sensor.h"

namespace boptgmm::testing {
namespace {

// tag36h11's printed image is 10 × 10 cells; the black square (the tag
// size) is the inner 8 × 8.
constexpr int kCells = 10;
constexpr double kCellsPerSize = 8.0;

double Coefficient(const CameraIntrinsics& k, std::size_t i) {
  return i < k.distortion.size() ? k.distortion[i] : 0.0;
}

// OpenCV's distortion of normalised coordinates (k1 k2 p1 p2 k3 k4 k5 k6).
Eigen::Vector2d Distort(const CameraIntrinsics& k, const Eigen::Vector2d& xy) {
  const double x = xy.x();
  const double y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = (1.0 + r2 * (Coefficient(k, 0) + r2 * (Coefficient(k, 1) + r2 * Coefficient(k, 4)))) /
                        (1.0 + r2 * (Coefficient(k, 5) + r2 * (Coefficient(k, 6) + r2 * Coefficient(k, 7))));
  const double p1 = Coefficient(k, 2);
  const double p2 = Coefficient(k, 3);
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

// The ray (z = 1) through image point (u, v): Newton's method on Distort.
Eigen::Vector3d Ray(const CameraIntrinsics& k, double u, double v) {
  const Eigen::Vector2d target((u - k.cx) / k.fx, (v - k.cy) / k.fy);
  if (k.distortion.empty()) return {target.x(), target.y(), 1.0};
  Eigen::Vector2d xy = target;
  for (int iteration = 0; iteration < 30; ++iteration) {
    const Eigen::Vector2d residual = Distort(k, xy) - target;
    if (residual.squaredNorm() < 1e-24) break;
    constexpr double h = 1e-7;
    Eigen::Matrix2d J;
    J.col(0) = (Distort(k, xy + Eigen::Vector2d(h, 0.0)) - Distort(k, xy - Eigen::Vector2d(h, 0.0))) / (2.0 * h);
    J.col(1) = (Distort(k, xy + Eigen::Vector2d(0.0, h)) - Distort(k, xy - Eigen::Vector2d(0.0, h))) / (2.0 * h);
    xy -= J.inverse() * residual;
  }
  return {xy.x(), xy.y(), 1.0};
}

struct Bounds {
  int left, top, right, bottom;  // [left, right) × [top, bottom)
};

// Pixel bounds of the square of half-width `half` (m) in the tag plane,
// from points along its edges (distortion bends them), padded by `pad`.
Bounds ProjectedBounds(const CameraIntrinsics& k, const SyntheticTag& tag, double half, int pad) {
  double left = 1e300, top = 1e300, right = -1e300, bottom = -1e300;
  constexpr int kPerEdge = 24;
  for (int edge = 0; edge < 4; ++edge) {
    for (int i = 0; i <= kPerEdge; ++i) {
      const double s = -half + 2.0 * half * i / kPerEdge;
      const double corner = edge < 2 ? -half : half;
      const Eigen::Vector3d q = edge % 2 == 0 ? Eigen::Vector3d(s, corner, 0.0) : Eigen::Vector3d(corner, s, 0.0);
      const Eigen::Vector3d p = tag.R_camera_tag * q + tag.p_camera_tag;
      if (p.z() <= 1e-6) continue;
      const Eigen::Vector2d uv = ProjectToImage(k, p);
      left = std::min(left, uv.x());
      right = std::max(right, uv.x());
      top = std::min(top, uv.y());
      bottom = std::max(bottom, uv.y());
    }
  }
  const auto clamp = [](double value, int high) {
    return static_cast<int>(std::clamp(value, 0.0, static_cast<double>(high)));
  };
  return {clamp(std::floor(left) - pad, k.width), clamp(std::floor(top) - pad, k.height),
          clamp(std::ceil(right) + pad + 1, k.width), clamp(std::ceil(bottom) + pad + 1, k.height)};
}

void BlurRows(std::vector<double>* image, int width, int height, const std::vector<double>& kernel,
              bool along_rows) {
  const int radius = static_cast<int>(kernel.size() / 2);
  std::vector<double> out(image->size());
  const int length = along_rows ? width : height;
  const int lines = along_rows ? height : width;
  for (int line = 0; line < lines; ++line) {
    for (int i = 0; i < length; ++i) {
      double sum = 0.0;
      for (int j = -radius; j <= radius; ++j) {
        const int at = std::clamp(i + j, 0, length - 1);
        const int index = along_rows ? line * width + at : at * width + line;
        sum += kernel[static_cast<std::size_t>(j + radius)] * (*image)[static_cast<std::size_t>(index)];
      }
      out[static_cast<std::size_t>(along_rows ? line * width + i : i * width + line)] = sum;
    }
  }
  *image = std::move(out);
}

}  // namespace

Eigen::Vector2d ProjectToImage(const CameraIntrinsics& k, const Eigen::Vector3d& p_camera) {
  const Eigen::Vector2d d = Distort(k, Eigen::Vector2d(p_camera.x() / p_camera.z(), p_camera.y() / p_camera.z()));
  return {k.fx * d.x() + k.cx, k.fy * d.y() + k.cy};
}

SyntheticOccluder OccluderOverTag(const CameraIntrinsics& k, const SyntheticTag& tag, double fraction) {
  const Bounds b = ProjectedBounds(k, tag, tag.size / 2.0, 0);
  SyntheticOccluder occluder;
  occluder.left = b.left - 2.0;
  occluder.right = b.left + fraction * (b.right - b.left);
  occluder.top = b.top - 2.0;
  occluder.bottom = b.bottom + 2.0;
  return occluder;
}

Eigen::Matrix3d TagFacingCamera(double yaw, double pitch) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitY()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

TagPairCase MakeTagPairCase(double distance, double yaw, double pitch, bool rotation, double tag_size) {
  TagPairCase c;
  c.distance = distance;
  c.yaw = yaw;
  c.pitch = pitch;
  c.rotation = rotation;
  const Eigen::Matrix3d R_camera_static = TagFacingCamera(yaw, pitch);
  // Printed width 10/8 of the tag size, 2 cm apart.
  const double half_separation = 0.5 * (1.25 * tag_size + 0.02);
  const Eigen::Vector3d centre(0.0, 0.0, distance);
  c.static_tag = {0, tag_size, R_camera_static, centre - R_camera_static * Eigen::Vector3d(half_separation, 0.0, 0.0)};
  const Eigen::Matrix3d R_static_reference = Eigen::AngleAxisd(0.17, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Vector3d p_static_reference(2.0 * half_separation, 0.01, 0.0);
  c.moving_reference = {1, tag_size, R_camera_static * R_static_reference,
                        c.static_tag.p_camera_tag + R_camera_static * p_static_reference};
  Eigen::Matrix3d R_static_moved = R_static_reference;
  Eigen::Vector3d p_static_moved = p_static_reference;
  if (rotation) {
    c.axis = Eigen::Vector3d(0.25, 0.95, 0.2).normalized();
    // Turn towards the camera: against the static tag's yaw.
    c.motion = (yaw > 0.0 ? -1.0 : 1.0) * 25.0 * std::numbers::pi / 180.0;
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(c.motion, c.axis).toRotationMatrix();
    // Hinged at its edge next to the static tag, as a door on its frame, so
    // that it never swings over the static tag.
    const Eigen::Vector3d hinge = p_static_reference + R_static_reference * Eigen::Vector3d(-0.625 * tag_size, 0.0, 0.0);
    R_static_moved = turn * R_static_reference;
    p_static_moved = hinge + turn * (p_static_reference - hinge);
  } else {
    c.axis = Eigen::Vector3d(0.6, 0.0, -0.8);
    c.motion = 0.03;
    p_static_moved = p_static_reference + c.motion * c.axis;
  }
  c.moving_moved = {1, tag_size, R_camera_static * R_static_moved,
                    c.static_tag.p_camera_tag + R_camera_static * p_static_moved};
  return c;
}

void RelativePose(const SyntheticTag& static_tag, const SyntheticTag& moving_tag, Eigen::Matrix3d* R_static_moving,
                  Eigen::Vector3d* p_static_moving) {
  *R_static_moving = static_tag.R_camera_tag.transpose() * moving_tag.R_camera_tag;
  *p_static_moving = static_tag.R_camera_tag.transpose() * (moving_tag.p_camera_tag - static_tag.p_camera_tag);
}

void RenderSyntheticTags(const SyntheticSceneOptions& options, CameraFrame* frame) {
  const CameraIntrinsics& k = options.intrinsics;
  const int width = k.width;
  const int height = k.height;
  std::vector<double> image(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
  for (int r = 0; r < height; ++r) {
    for (int c = 0; c < width; ++c) {
      image[static_cast<std::size_t>(r * width + c)] =
          options.background_left +
          (options.background_right - options.background_left) * c / std::max(1, width - 1);
    }
  }

  std::map<int, std::vector<std::uint8_t>> patterns;
  // n² sub-samples on a lattice whose x and y projections are all distinct
  // (an n-rooks pattern): an edge along a pixel row or column is then
  // resolved to 1/n² px, not 1/n as on a square grid.
  const int n = std::max(1, options.supersampling);
  const int samples = n * n;
  int step = std::max(1, static_cast<int>(std::lround(0.618 * samples)));
  while (std::gcd(step, samples) != 1) ++step;
  std::vector<Eigen::Vector2d> offsets(static_cast<std::size_t>(samples));
  for (int i = 0; i < samples; ++i) {
    offsets[static_cast<std::size_t>(i)] =
        Eigen::Vector2d((i + 0.5) / samples - 0.5, ((i * step) % samples + 0.5) / samples - 0.5);
  }
  for (const SyntheticTag& tag : options.tags) {
    auto found = patterns.find(tag.id);
    if (found == patterns.end()) found = patterns.emplace(tag.id, Tag36h11Image(tag.id)).first;
    const std::vector<std::uint8_t>& pattern = found->second;
    const double cell = tag.size / kCellsPerSize;
    const double half_printed = cell * kCells / 2.0;
    const Eigen::Vector3d normal = tag.R_camera_tag.col(2);
    const double plane = normal.dot(tag.p_camera_tag);
    const Bounds b = ProjectedBounds(k, tag, half_printed, 2);
    for (int r = b.top; r < b.bottom; ++r) {
      for (int c = b.left; c < b.right; ++c) {
        double sum = 0.0;
        int covered = 0;
        {
          for (const Eigen::Vector2d& offset : offsets) {
            // Pixel (c, r) covers [c − ½, c + ½] × [r − ½, r + ½].
            const double u = c + offset.x();
            const double v = r + offset.y();
            const Eigen::Vector3d ray = Ray(k, u, v);
            const double along = normal.dot(ray);
            if (std::abs(along) < 1e-12) continue;
            const double lambda = plane / along;
            if (lambda <= 0.0) continue;
            const Eigen::Vector3d q = tag.R_camera_tag.transpose() * (lambda * ray - tag.p_camera_tag);
            const int col = static_cast<int>(std::floor(q.x() / cell + kCells / 2.0));
            const int row = static_cast<int>(std::floor(q.y() / cell + kCells / 2.0));
            if (col < 0 || col >= kCells || row < 0 || row >= kCells) continue;
            sum += pattern[static_cast<std::size_t>(row * kCells + col)] < 128 ? options.black : options.white;
            ++covered;
          }
        }
        double& pixel = image[static_cast<std::size_t>(r * width + c)];
        pixel = (sum + pixel * (samples - covered)) / samples;
      }
    }
  }

  for (const SyntheticOccluder& o : options.occluders) {
    const int left = std::clamp(static_cast<int>(std::lround(o.left)), 0, width);
    const int right = std::clamp(static_cast<int>(std::lround(o.right)), 0, width);
    const int top = std::clamp(static_cast<int>(std::lround(o.top)), 0, height);
    const int bottom = std::clamp(static_cast<int>(std::lround(o.bottom)), 0, height);
    for (int r = top; r < bottom; ++r) {
      for (int c = left; c < right; ++c) image[static_cast<std::size_t>(r * width + c)] = o.value;
    }
  }

  if (options.blur_sigma > 0.0) {
    const int radius = static_cast<int>(std::ceil(3.0 * options.blur_sigma));
    std::vector<double> kernel(static_cast<std::size_t>(2 * radius + 1));
    double total = 0.0;
    for (int i = -radius; i <= radius; ++i) {
      const double w = std::exp(-0.5 * i * i / (options.blur_sigma * options.blur_sigma));
      kernel[static_cast<std::size_t>(i + radius)] = w;
      total += w;
    }
    for (double& w : kernel) w /= total;
    BlurRows(&image, width, height, kernel, true);
    BlurRows(&image, width, height, kernel, false);
  }

  std::mt19937_64 generator(options.seed);
  std::normal_distribution<double> noise(0.0, options.noise_sigma > 0.0 ? options.noise_sigma : 1.0);
  frame->width = width;
  frame->height = height;
  frame->gray.resize(image.size());
  for (std::size_t i = 0; i < image.size(); ++i) {
    const double value = image[i] + (options.noise_sigma > 0.0 ? noise(generator) : 0.0);
    frame->gray[i] = static_cast<std::uint8_t>(std::clamp(std::lround(value), 0L, 255L));
  }
}

}  // namespace boptgmm::testing
