#include "boptgmm/domain/optimizer/recommendation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <utility>

#include <boost/math/special_functions/beta.hpp>

#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// FNV-1a over the bytes: identical points (bit for bit) pool their trials.
std::size_t HashPoint(const Eigen::VectorXd& unit) {
  return static_cast<std::size_t>(Fnv1a().Add(unit).value());
}

bool SamePoint(const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return BitEqual(a, b); }

}  // namespace

bool RecommendationOptions::IsValid(std::string* error) const {
  std::ostringstream message;
  if (!(cost_scale > 0.0 && std::isfinite(cost_scale))) {
    message << "cost_scale " << cost_scale << " is not positive and finite; ";
  }
  if (episodes_per_trial < 1) message << "episodes_per_trial " << episodes_per_trial << " < 1; ";
  if (!(prior_strength > 0.0 && std::isfinite(prior_strength))) {
    message << "prior_strength " << prior_strength << " is not positive and finite; ";
  }
  if (!(confidence > 0.0 && confidence < 1.0)) {
    message << "confidence " << confidence << " is not in (0, 1); ";
  }
  if (!(challenger_probability > 0.0 && challenger_probability < 1.0)) {
    message << "challenger_probability " << challenger_probability << " is not in (0, 1); ";
  }
  if (max_trials_per_point < 1) {
    message << "max_trials_per_point " << max_trials_per_point << " < 1; ";
  }
  const std::string text = message.str();
  if (error != nullptr) *error = text;
  return text.empty();
}

Recommender::Recommender(const SearchSpace& space, RecommendationOptions options)
    : default_x_(space.default_point()),
      default_unit_(space.default_unit()),
      options_(std::move(options)) {
  std::string error;
  if (!options_.IsValid(&error)) throw InvalidArgument("RecommendationOptions: " + error);
  current_.x = default_x_;
  current_.unit = default_unit_;
  current_.trial = -1;
  current_.evaluations = 0;
  current_.mean_cost = kNaN;
  current_.score = kNaN;
}

void Recommender::CheckCost(double cost) const {
  if (options_.rule != RecommendationRule::kSuccessLowerBound) return;
  // Rounding in the caller's cost = scale·(1 − k/n) must not be an error.
  const double slack = 1e-9 * options_.cost_scale;
  if (cost < -slack || cost > options_.cost_scale + slack) {
    std::ostringstream message;
    message << "cost " << cost << " is outside [0, " << options_.cost_scale
            << "], the failure-fraction costs the kSuccessLowerBound recommendation rule needs "
               "(set RecommendationOptions::cost_scale, or choose another rule)";
    throw InvalidArgument(message.str());
  }
}

void Recommender::RefreshQuantiles(Group* group, double anchor_rate) const {
  if (group->cached_count == group->count && group->cached_anchor == anchor_rate) return;
  const double n = static_cast<double>(options_.episodes_per_trial) * group->count;
  const double failures =
      std::clamp(group->cost_sum / options_.cost_scale * options_.episodes_per_trial, 0.0, n);
  const double a = options_.prior_strength * anchor_rate + (n - failures);
  const double b = options_.prior_strength * (1.0 - anchor_rate) + failures;
  group->cached_bound = boost::math::ibeta_inv(a, b, 1.0 - options_.confidence);
  group->cached_challenge = boost::math::ibeta_inv(a, b, 1.0 - options_.challenger_probability);
  group->cached_count = group->count;
  group->cached_anchor = anchor_rate;
}

double Recommender::Score(int group_index, const Surrogate* surrogate, double anchor_rate) {
  Group& group = groups_[group_index];
  switch (options_.rule) {
    case RecommendationRule::kLowestObservedCost:
      return group.cost_sum / group.count;
    case RecommendationRule::kLowestPredictedCost:
      return surrogate->predicted_means[group.first_trial];
    case RecommendationRule::kSuccessLowerBound: {
      if (group_index == default_group_) {
        const double n = static_cast<double>(options_.episodes_per_trial) * group.count;
        const double failures = std::clamp(
            group.cost_sum / options_.cost_scale * options_.episodes_per_trial, 0.0, n);
        return (n - failures + 1.0) / (n + 2.0);
      }
      RefreshQuantiles(&group, anchor_rate);
      return group.cached_bound;
    }
  }
  return kNaN;
}

void Recommender::UpdateChallenger(const TrialHistory& history, double anchor_rate,
                                   int recommended, double recommended_score) {
  challenger_.reset();
  if (options_.rule != RecommendationRule::kSuccessLowerBound) return;
  double best_mean = -1.0;
  for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
    Group& group = groups_[g];
    if (g == recommended || group.failed || group.count >= options_.max_trials_per_point) continue;
    RefreshQuantiles(&group, anchor_rate);
    // P(p > score) ≥ q  ⇔  the (1 − q)-quantile exceeds the score.
    if (group.cached_challenge <= recommended_score) continue;
    const double n = static_cast<double>(options_.episodes_per_trial) * group.count;
    const double failures =
        std::clamp(group.cost_sum / options_.cost_scale * options_.episodes_per_trial, 0.0, n);
    const double mean = (options_.prior_strength * anchor_rate + n - failures) /
                        (options_.prior_strength + n);
    if (mean > best_mean) {
      best_mean = mean;
      const Trial& first = history[group.first_trial];
      challenger_ = Challenger{first.x, group.first_trial, group.count, mean};
    }
  }
}

bool Recommender::Update(const TrialHistory& history, const Surrogate* surrogate) {
  if (needs_surrogate() && surrogate == nullptr && history.num_valid() > 0) {
    throw InvalidArgument("Recommender: the kLowestPredictedCost rule needs the surrogate");
  }
  for (; seen_ < history.size(); ++seen_) {
    recommended_before_.push_back(current_.trial);
    const Trial& trial = history[seen_];
    std::vector<int>& bucket = group_index_[HashPoint(trial.unit)];
    int found = -1;
    for (const int g : bucket) {
      if (SamePoint(history[groups_[g].first_trial].unit, trial.unit)) {
        found = g;
        break;
      }
    }
    if (found < 0) {
      found = static_cast<int>(groups_.size());
      groups_.push_back(Group{seen_, 0, 0.0, false});
      bucket.push_back(found);
      if (SamePoint(trial.unit, default_unit_)) default_group_ = found;
    }
    Group& group = groups_[found];
    if (group.count > 0) ++repeated_trials_;
    ++group.count;
    if (trial.failed) {
      group.failed = true;
    } else {
      group.cost_sum += trial.cost;
    }
  }

  // The success rate every point's prior is centred on: the default point's
  // when it was evaluated, else the pooled rate of all valid points.
  double anchor_rate = 0.5;
  if (options_.rule == RecommendationRule::kSuccessLowerBound) {
    double failures = 0.0;
    double episodes = 0.0;
    for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
      const Group& group = groups_[g];
      if (group.failed) continue;
      if (default_group_ >= 0 && !groups_[default_group_].failed && g != default_group_) continue;
      const double n = static_cast<double>(options_.episodes_per_trial) * group.count;
      episodes += n;
      failures += std::clamp(group.cost_sum / options_.cost_scale * options_.episodes_per_trial,
                             0.0, n);
    }
    anchor_rate = (episodes - failures + 1.0) / (episodes + 2.0);
  }

  // Lower key is better; the current group keeps its place on ties, otherwise
  // the oldest group among the best wins.
  const bool higher_is_better = options_.rule == RecommendationRule::kSuccessLowerBound;
  int best = -1;
  double best_key = std::numeric_limits<double>::infinity();
  double best_score = kNaN;
  double current_key = kNaN;
  double current_score = kNaN;
  for (int g = 0; g < static_cast<int>(groups_.size()); ++g) {
    const Group& group = groups_[g];
    if (group.failed) continue;
    const double score = Score(g, surrogate, anchor_rate);
    const double key = higher_is_better ? -score : score;
    if (best < 0 || key < best_key) {
      best = g;
      best_key = key;
      best_score = score;
    }
    if (g == current_group_) {
      current_key = key;
      current_score = score;
    }
  }
  if (best < 0) return false;  // nothing valid yet: keep the default point
  if (current_group_ >= 0 && !groups_[current_group_].failed && current_key == best_key) {
    best = current_group_;
    best_score = current_score;
  }

  UpdateChallenger(history, anchor_rate, best, best_score);

  const Group& chosen = groups_[best];
  const Trial& first = history[chosen.first_trial];
  const bool changed = !SamePoint(first.unit, current_.unit);
  current_group_ = best;
  current_.x = first.x;
  current_.unit = first.unit;
  current_.trial = chosen.first_trial;
  current_.evaluations = chosen.count;
  current_.mean_cost = chosen.cost_sum / chosen.count;
  current_.score = best_score;
  return changed;
}

}  // namespace boptgmm
