#pragma once
/// @file
/// The port through which predicted velocities are delivered.

#include <string>

#include <Eigen/Core>

namespace boptgmm {

/// Somewhere a table of velocities ṡ goes (a CSV file, standard output). Not
/// copyable or movable.
class VelocitySink {
 public:
  virtual ~VelocitySink() = default;
  VelocitySink(const VelocitySink&) = delete;
  VelocitySink& operator=(const VelocitySink&) = delete;
  VelocitySink(VelocitySink&&) = delete;
  VelocitySink& operator=(VelocitySink&&) = delete;

  /// Writes N velocities, one per row (m/s, object frame), exactly as given.
  /// @throws ExternalError (a subclass) when writing fails.
  void Write(const Eigen::MatrixXd& velocities) { DoWrite(velocities); }

  /// Where the velocities go, for messages.
  std::string Describe() const { return DoDescribe(); }

 protected:
  VelocitySink() = default;

 private:
  virtual void DoWrite(const Eigen::MatrixXd& velocities) = 0;
  virtual std::string DoDescribe() const = 0;
};

}  // namespace boptgmm
