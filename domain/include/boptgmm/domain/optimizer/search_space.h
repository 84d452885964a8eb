#pragma once
/// @file
/// The optimiser's search space: a box of D continuous parameters.
///
/// The optimiser works in the unit cube [0, 1]^D; the box maps each unit
/// coordinate u_i to lower_i + u_i·(upper_i − lower_i). A default point (the
/// configuration evaluated first, SMAC's "default configuration") is part of
/// the space; for an UpdateSpace it is the identity update, the box centre.

#include <string>
#include <vector>

#include <Eigen/Core>

namespace boptgmm {

class UpdateSpace;

/// An immutable box [lower, upper] ⊂ R^D with parameter names and a default
/// point. Copyable and movable.
class SearchSpace {
 public:
  /// A box from plain bounds. `names` may be empty (then "x0", "x1", ...).
  /// The default point is the centre of the box.
  /// @throws InvalidArgument for D = 0, lower/upper/names of different sizes,
  ///         non-finite bounds, or lower_i ≥ upper_i (empty or inverted).
  static SearchSpace FromBounds(const Eigen::VectorXd& lower, const Eigen::VectorXd& upper,
                                std::vector<std::string> names = {});

  /// The box of an update space (its lower(), upper(), names()); the default
  /// point is its Identity(), the zero update.
  /// @throws InvalidArgument if the update space has no coordinates.
  static SearchSpace FromUpdateSpace(const UpdateSpace& update_space);

  /// The same box with another default point (in box units).
  /// @throws InvalidArgument for a wrong size, non-finite entries or a point
  ///         outside the box.
  SearchSpace WithDefaultPoint(const Eigen::VectorXd& default_point) const;

  /// D, the number of parameters.
  int dimension() const { return static_cast<int>(lower_.size()); }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const std::vector<std::string>& names() const { return names_; }
  /// The default point in box units.
  const Eigen::VectorXd& default_point() const { return default_point_; }
  /// The default point in the unit cube (ToUnit(default_point())).
  const Eigen::VectorXd& default_unit() const { return default_unit_; }

  /// lower + unit ⊙ (upper − lower), clamped to the box so that rounding
  /// never leaves it. @throws InvalidArgument on wrong size or non-finite entries.
  Eigen::VectorXd FromUnit(const Eigen::Ref<const Eigen::VectorXd>& unit) const;
  /// (x − lower) ⊘ (upper − lower), clamped to [0, 1].
  /// @throws InvalidArgument on wrong size or non-finite entries.
  Eigen::VectorXd ToUnit(const Eigen::Ref<const Eigen::VectorXd>& x) const;
  /// Whether x has D finite entries inside the box.
  bool Contains(const Eigen::Ref<const Eigen::VectorXd>& x) const;

 private:
  SearchSpace() = default;

  Eigen::VectorXd lower_;
  Eigen::VectorXd upper_;
  std::vector<std::string> names_;
  Eigen::VectorXd default_point_;
  Eigen::VectorXd default_unit_;
};

}  // namespace boptgmm
