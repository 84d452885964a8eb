#include "boptgmm/domain/demonstration.h"

#include <cmath>
#include <sstream>
#include <string>

#include "boptgmm/domain/errors.h"

namespace boptgmm {
namespace {

[[noreturn]] void Fail(std::size_t demo, const std::string& what) {
  throw InvalidArgument("BuildTrainingRows: demonstration " + std::to_string(demo) + ": " +
                        what);
}

std::string Number(double value) {
  std::ostringstream out;
  out.precision(17);
  out << value;
  return out.str();
}

// Shapes, finiteness and time order of one demonstration.
void CheckDemonstration(const Demonstration& demo, std::size_t index, Eigen::Index state_dim) {
  const Eigen::Index n = demo.positions.rows();
  if (demo.positions.cols() != state_dim) {
    Fail(index, "positions have " + std::to_string(demo.positions.cols()) +
                    " columns, expected " + std::to_string(state_dim) +
                    " (the state dimension of demonstration 0)");
  }
  if (demo.times.size() != n) {
    Fail(index, "has " + std::to_string(demo.times.size()) + " times but " +
                    std::to_string(n) + " position rows");
  }
  if (demo.velocities && (demo.velocities->rows() != n || demo.velocities->cols() != state_dim)) {
    Fail(index, "velocities are " + std::to_string(demo.velocities->rows()) + "x" +
                    std::to_string(demo.velocities->cols()) + ", positions are " +
                    std::to_string(n) + "x" + std::to_string(state_dim));
  }
  // Recorded velocities need no differencing, so one sample is enough then.
  const Eigen::Index minimum = demo.velocities ? 1 : 2;
  if (n < minimum) {
    Fail(index, "has " + std::to_string(n) + " samples, needs at least " +
                    std::to_string(minimum) +
                    (demo.velocities ? "" : " to estimate velocities by differences"));
  }
  for (Eigen::Index t = 0; t < n; ++t) {
    if (!std::isfinite(demo.times(t))) {
      Fail(index, "time of sample " + std::to_string(t) + " is not finite");
    }
    if (t > 0 && !(demo.times(t) > demo.times(t - 1))) {
      Fail(index, "times are not strictly increasing at sample " + std::to_string(t) + " (t[" +
                      std::to_string(t - 1) + "] = " + Number(demo.times(t - 1)) + ", t[" +
                      std::to_string(t) + "] = " + Number(demo.times(t)) + ")");
    }
    for (Eigen::Index i = 0; i < state_dim; ++i) {
      if (!std::isfinite(demo.positions(t, i))) {
        Fail(index, "position of sample " + std::to_string(t) + ", coordinate " +
                        std::to_string(i) + " is not finite");
      }
      if (demo.velocities && !std::isfinite((*demo.velocities)(t, i))) {
        Fail(index, "velocity of sample " + std::to_string(t) + ", coordinate " +
                        std::to_string(i) + " is not finite");
      }
    }
  }
}

// Rows [s, ṡ] this demonstration contributes.
Eigen::Index RowCount(const Demonstration& demo, VelocityEstimate estimate) {
  const Eigen::Index n = demo.positions.rows();
  if (demo.velocities) return n;
  return estimate == VelocityEstimate::kBackwardDifference ? n - 1 : n;
}

// Writes this demonstration's rows into rows.middleRows(first, RowCount(...)).
void FillRows(const Demonstration& demo, std::size_t index, VelocityEstimate estimate,
              Eigen::Index first, Eigen::MatrixXd& rows) {
  const Eigen::Index n = demo.positions.rows();
  const Eigen::Index dim = demo.positions.cols();
  if (demo.velocities) {
    rows.block(first, 0, n, dim) = demo.positions;
    rows.block(first, dim, n, dim) = *demo.velocities;
    return;
  }
  // Row r holds sample t's position and the difference quotient over samples a < b.
  const auto write = [&](Eigen::Index r, Eigen::Index t, Eigen::Index a, Eigen::Index b) {
    const double dt = demo.times(b) - demo.times(a);
    for (Eigen::Index i = 0; i < dim; ++i) {
      const double v = (demo.positions(b, i) - demo.positions(a, i)) / dt;
      // A tiny time step can overflow the quotient although both inputs are finite.
      if (!std::isfinite(v)) {
        Fail(index, "velocity estimate of sample " + std::to_string(t) + ", coordinate " +
                        std::to_string(i) + " overflows (time step " + Number(dt) + " s)");
      }
      rows(r, i) = demo.positions(t, i);
      rows(r, dim + i) = v;
    }
  };
  if (estimate == VelocityEstimate::kBackwardDifference) {
    for (Eigen::Index t = 1; t < n; ++t) write(first + t - 1, t, t - 1, t);
    return;
  }
  write(first, 0, 0, 1);
  for (Eigen::Index t = 1; t + 1 < n; ++t) write(first + t, t, t - 1, t + 1);
  write(first + n - 1, n - 1, n - 2, n - 1);
}

}  // namespace

Eigen::MatrixXd BuildTrainingRows(const std::vector<Demonstration>& demonstrations,
                                  const TrainingRowOptions& options) {
  if (demonstrations.empty()) {
    throw InvalidArgument("BuildTrainingRows: the list of demonstrations is empty");
  }
  const Eigen::Index state_dim = demonstrations.front().positions.cols();
  if (state_dim < 1) Fail(0, "positions have no columns (state dimension 0)");

  Eigen::Index total = 0;
  for (std::size_t d = 0; d < demonstrations.size(); ++d) {
    CheckDemonstration(demonstrations[d], d, state_dim);
    total += RowCount(demonstrations[d], options.velocity_estimate);
  }

  Eigen::MatrixXd rows(total, 2 * state_dim);
  Eigen::Index first = 0;
  for (std::size_t d = 0; d < demonstrations.size(); ++d) {
    FillRows(demonstrations[d], d, options.velocity_estimate, first, rows);
    first += RowCount(demonstrations[d], options.velocity_estimate);
  }
  return rows;
}

}  // namespace boptgmm
