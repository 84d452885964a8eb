#include <string>

#include "boptgmm/application/ports/demo_sink.h"
#include "boptgmm/application/ports/demo_source.h"
#include "boptgmm/application/ports/point_source.h"
#include "boptgmm/domain/errors.h"

namespace boptgmm {

std::vector<Demonstration> DemoSource::Load() {
  std::vector<Demonstration> demonstrations = DoLoad();
  // Every adapter would otherwise repeat this check; an empty source is an
  // outside problem (an empty file), not a programming error.
  if (demonstrations.empty()) {
    throw ExternalError(Describe() + ": contains no demonstrations");
  }
  return demonstrations;
}

void DemoSink::Save(const std::vector<Demonstration>& demonstrations) {
  if (demonstrations.empty()) {
    throw InvalidArgument("DemoSink::Save(" + Describe() + "): no demonstrations to save");
  }
  const Demonstration& first = demonstrations.front();
  for (std::size_t i = 0; i < demonstrations.size(); ++i) {
    const Demonstration& demo = demonstrations[i];
    const std::string name = "demonstration " + std::to_string(i);
    if (demo.positions.cols() != first.positions.cols()) {
      throw InvalidArgument("DemoSink::Save: " + name + " has " +
                            std::to_string(demo.positions.cols()) +
                            " position columns, demonstration 0 has " +
                            std::to_string(first.positions.cols()));
    }
    if (demo.times.size() != demo.positions.rows()) {
      throw InvalidArgument("DemoSink::Save: " + name + " has " +
                            std::to_string(demo.times.size()) + " times but " +
                            std::to_string(demo.positions.rows()) + " position rows");
    }
    if (demo.velocities.has_value() != first.velocities.has_value()) {
      throw InvalidArgument("DemoSink::Save: " + name +
                            (demo.velocities ? " has" : " has no") +
                            " velocities but demonstration 0" +
                            (first.velocities ? " has" : " has none"));
    }
    if (demo.velocities && (demo.velocities->rows() != demo.positions.rows() ||
                            demo.velocities->cols() != demo.positions.cols())) {
      throw InvalidArgument("DemoSink::Save: " + name + " velocities are " +
                            std::to_string(demo.velocities->rows()) + "x" +
                            std::to_string(demo.velocities->cols()) + ", positions " +
                            std::to_string(demo.positions.rows()) + "x" +
                            std::to_string(demo.positions.cols()));
    }
  }
  DoSave(demonstrations);
}

Eigen::MatrixXd PointSource::Load(int state_dim) {
  if (state_dim < 1) {
    throw InvalidArgument("PointSource::Load: state_dim must be >= 1, got " +
                          std::to_string(state_dim));
  }
  Eigen::MatrixXd points = DoLoad(state_dim);
  if (points.cols() != state_dim) {
    // An adapter that returns the wrong shape is broken, not its input.
    throw InvalidArgument("PointSource::Load(" + Describe() + "): adapter returned " +
                          std::to_string(points.cols()) + " columns for state_dim " +
                          std::to_string(state_dim));
  }
  return points;
}

}  // namespace boptgmm
