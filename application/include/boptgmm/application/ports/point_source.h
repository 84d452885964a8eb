#pragma once
/// @file
/// The port through which query states for a policy are obtained.

#include <string>

#include <Eigen/Core>

namespace boptgmm {

/// A list of states s at which to evaluate a policy. Not copyable or movable.
class PointSource {
 public:
  virtual ~PointSource() = default;
  PointSource(const PointSource&) = delete;
  PointSource& operator=(const PointSource&) = delete;
  PointSource(PointSource&&) = delete;
  PointSource& operator=(PointSource&&) = delete;

  /// All points, one per row: an N × state_dim matrix (metres, object frame),
  /// every entry finite. N may be 0.
  /// @param state_dim the dimension the caller's policy expects (>= 1).
  /// @throws ExternalError (a subclass) when the source cannot be read, is
  ///         malformed or has a different number of columns than state_dim.
  Eigen::MatrixXd Load(int state_dim);

  /// Where the points come from, for messages.
  std::string Describe() const { return DoDescribe(); }

 protected:
  PointSource() = default;

 private:
  virtual Eigen::MatrixXd DoLoad(int state_dim) = 0;
  virtual std::string DoDescribe() const = 0;
};

}  // namespace boptgmm
