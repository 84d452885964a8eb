#include "boptgmm/adapters/synthetic/synthetic_demos.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

// Minimum-jerk progress 10τ³ − 15τ⁴ + 6τ⁵: zero speed and acceleration at
// both ends, a bell-shaped speed in between, as in human reaching.
double MinimumJerk(double tau) {
  return tau * tau * tau * (10.0 + tau * (-15.0 + 6.0 * tau));
}

Demonstration Generate(const SyntheticDemoConfig& config, int index) {
  RandomEngine rng(DeriveSeed(config.seed, static_cast<std::uint64_t>(index)));
  Eigen::Vector3d start;
  for (int i = 0; i < 3; ++i) {
    start(i) = config.start_box_min(i) +
               UniformUnit(rng) * (config.start_box_max(i) - config.start_box_min(i));
  }
  const double drawn_duration =
      config.min_duration_s + UniformUnit(rng) * (config.max_duration_s - config.min_duration_s);
  // Whole samples, ending exactly at τ = 1 (the attractor).
  const int intervals =
      std::max(1, static_cast<int>(std::lround(drawn_duration * config.sample_rate_hz)));

  // Quadratic Bézier start -> control -> origin: the path bends so that the
  // final approach comes in along approach_axis, as a hand approaching a
  // handle from the front does; the control point varies per demo.
  const double distance = start.norm();
  const Eigen::Vector3d control =
      config.approach_fraction * (0.75 + 0.5 * UniformUnit(rng)) * distance *
      config.approach_axis.normalized();
  const double phase0 = config.start_phase;
  const double progress0 = MinimumJerk(phase0);

  Demonstration demo;
  demo.times.resize(intervals + 1);
  demo.positions.resize(intervals + 1, 3);
  for (int j = 0; j <= intervals; ++j) {
    const double t = j / config.sample_rate_hz;
    const double phase = phase0 + (1.0 - phase0) * (static_cast<double>(j) / intervals);
    const double progress = (MinimumJerk(phase) - progress0) / (1.0 - progress0);
    const double u = progress;
    Eigen::Vector3d p = (1.0 - u) * (1.0 - u) * start + 2.0 * u * (1.0 - u) * control;
    for (int i = 0; i < 3; ++i) p(i) += config.jitter_m * StandardNormal(rng);
    demo.times(j) = t;
    demo.positions.row(j) = p.transpose();
  }
  return demo;
}

class SyntheticDemoSource final : public DemoSource {
 public:
  explicit SyntheticDemoSource(const SyntheticDemoConfig& config) : config_(config) {}

 private:
  std::vector<Demonstration> DoLoad() override {
    std::vector<Demonstration> demos;
    demos.reserve(static_cast<std::size_t>(config_.num_demos));
    for (int i = 0; i < config_.num_demos; ++i) demos.push_back(Generate(config_, i));
    return demos;
  }

  std::string DoDescribe() const override {
    return "synthetic(demos=" + std::to_string(config_.num_demos) +
           ", seed=" + std::to_string(config_.seed) + ")";
  }

  SyntheticDemoConfig config_;
};

}  // namespace

bool SyntheticDemoConfig::IsValid(std::string* error) const {
  std::ostringstream why;
  why.precision(17);
  if (num_demos < 1) {
    why << "num_demos must be >= 1, got " << num_demos;
  } else if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz)) {
    why << "sample_rate_hz must be finite and > 0, got " << sample_rate_hz;
  } else if (!(min_duration_s > 0.0) || !(min_duration_s <= max_duration_s) ||
             !std::isfinite(max_duration_s)) {
    why << "durations must satisfy 0 < min_duration_s <= max_duration_s < inf, got ["
        << min_duration_s << ", " << max_duration_s << "]";
  } else if (!start_box_min.allFinite() || !start_box_max.allFinite() ||
             !(start_box_min.array() <= start_box_max.array()).all()) {
    why << "start box must be finite with min <= max, got min [" << start_box_min.transpose()
        << "], max [" << start_box_max.transpose() << "]";
  } else if (!approach_axis.allFinite() || !(approach_axis.norm() > 0.0)) {
    why << "approach_axis must be finite and non-zero, got [" << approach_axis.transpose() << "]";
  } else if (!(approach_fraction >= 0.0) || !std::isfinite(approach_fraction)) {
    why << "approach_fraction must be finite and >= 0, got " << approach_fraction;
  } else if (!(start_phase >= 0.0 && start_phase < 1.0)) {
    why << "start_phase must be in [0, 1), got " << start_phase;
  } else if (!(jitter_m >= 0.0) || !std::isfinite(jitter_m)) {
    why << "jitter_m must be finite and >= 0, got " << jitter_m;
  } else {
    return true;
  }
  if (error != nullptr) *error = why.str();
  return false;
}

std::unique_ptr<DemoSource> MakeSyntheticDemoSource(const SyntheticDemoConfig& config) {
  std::string why;
  if (!config.IsValid(&why)) throw InvalidArgument("SyntheticDemoConfig: " + why);
  return std::make_unique<SyntheticDemoSource>(config);
}

}  // namespace boptgmm
