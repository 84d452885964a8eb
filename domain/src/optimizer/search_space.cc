#include "boptgmm/domain/optimizer/search_space.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/update_space.h"

namespace boptgmm {
namespace {

void CheckVector(const Eigen::Ref<const Eigen::VectorXd>& v, int dims, const char* what) {
  if (v.size() != dims) {
    std::ostringstream message;
    message << "SearchSpace: " << what << " has " << v.size() << " entries, the space has "
            << dims << " dimensions";
    throw InvalidArgument(message.str());
  }
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) {
      std::ostringstream message;
      message << "SearchSpace: " << what << "[" << i << "] = " << v[i] << " is not finite";
      throw InvalidArgument(message.str());
    }
  }
}

}  // namespace

SearchSpace SearchSpace::FromBounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                    std::vector<std::string> names) {
  if (lower.size() == 0) throw InvalidArgument("SearchSpace: the bounds are empty (D = 0)");
  if (upper.size() != lower.size()) {
    std::ostringstream message;
    message << "SearchSpace: lower has " << lower.size() << " entries but upper has "
            << upper.size();
    throw InvalidArgument(message.str());
  }
  const int dims = static_cast<int>(lower.size());
  CheckVector(lower, dims, "lower");
  CheckVector(upper, dims, "upper");
  for (int i = 0; i < dims; ++i) {
    // A zero-width box cannot be mapped to the unit cube, so it is as invalid
    // as an inverted one.
    if (!(lower[i] < upper[i])) {
      std::ostringstream message;
      message << "SearchSpace: bounds of parameter " << i << " are empty or inverted (lower "
              << lower[i] << " >= upper " << upper[i] << ")";
      throw InvalidArgument(message.str());
    }
  }
  if (names.empty()) {
    for (int i = 0; i < dims; ++i) {
      // Appending (not "x" + ...) sidesteps GCC 12's false -Wrestrict.
      std::string name = "x";
      name += std::to_string(i);
      names.push_back(std::move(name));
    }
  } else if (static_cast<int>(names.size()) != dims) {
    std::ostringstream message;
    message << "SearchSpace: " << names.size() << " names for " << dims << " parameters";
    throw InvalidArgument(message.str());
  }
  SearchSpace space;
  space.lower_ = lower;
  space.upper_ = upper;
  space.names_ = std::move(names);
  space.default_point_ = 0.5 * (lower + upper);
  space.default_unit_ = space.ToUnit(space.default_point_);
  return space;
}

SearchSpace SearchSpace::FromUpdateSpace(const UpdateSpace& update_space) {
  if (update_space.dimension() == 0) {
    throw InvalidArgument("SearchSpace: the update space has no coordinates");
  }
  return FromBounds(update_space.lower(), update_space.upper(), update_space.names())
      .WithDefaultPoint(update_space.Identity());
}

SearchSpace SearchSpace::WithDefaultPoint(const Eigen::VectorXd& default_point) const {
  CheckVector(default_point, dimension(), "default point");
  if (!Contains(default_point)) {
    std::ostringstream message;
    message << "SearchSpace: the default point lies outside the box";
    for (int i = 0; i < dimension(); ++i) {
      if (default_point[i] < lower_[i] || default_point[i] > upper_[i]) {
        message << " (parameter " << i << " = " << default_point[i] << " not in [" << lower_[i]
                << ", " << upper_[i] << "])";
        break;
      }
    }
    throw InvalidArgument(message.str());
  }
  SearchSpace space = *this;
  space.default_point_ = default_point;
  space.default_unit_ = ToUnit(default_point);
  return space;
}

Eigen::VectorXd SearchSpace::FromUnit(const Eigen::Ref<const Eigen::VectorXd>& unit) const {
  CheckVector(unit, dimension(), "unit point");
  Eigen::VectorXd x(dimension());
  for (int i = 0; i < dimension(); ++i) {
    x[i] = std::clamp(lower_[i] + unit[i] * (upper_[i] - lower_[i]), lower_[i], upper_[i]);
  }
  return x;
}

Eigen::VectorXd SearchSpace::ToUnit(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  CheckVector(x, dimension(), "point");
  Eigen::VectorXd unit(dimension());
  for (int i = 0; i < dimension(); ++i) {
    unit[i] = std::clamp((x[i] - lower_[i]) / (upper_[i] - lower_[i]), 0.0, 1.0);
  }
  return unit;
}

bool SearchSpace::Contains(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  if (x.size() != dimension()) return false;
  for (int i = 0; i < dimension(); ++i) {
    if (!std::isfinite(x[i]) || x[i] < lower_[i] || x[i] > upper_[i]) return false;
  }
  return true;
}

}  // namespace boptgmm
