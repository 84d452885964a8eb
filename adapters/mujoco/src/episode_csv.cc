#include "boptgmm/adapters/mujoco/episode_csv.h"

#include <charconv>
#include <string>

#include "boptgmm/domain/errors.h"
#include "boptgmm/infrastructure/atomic_file.h"

namespace boptgmm {
namespace {

void Append(std::string& line, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  line.append(buffer, result.ptr);
}

void AppendVector(std::string& line, const Eigen::Vector3d& v) {
  for (int i = 0; i < 3; ++i) {
    line += ',';
    Append(line, v(i));
  }
}

}  // namespace

void WriteDemonstrationCsv(const std::filesystem::path& path,
                           const std::vector<EpisodeOutcome>& episodes) {
  for (std::size_t i = 0; i < episodes.size(); ++i) {
    if (episodes[i].trajectory.size() < 2) {
      throw InvalidArgument("WriteDemonstrationCsv: episode " + std::to_string(i) +
                            " has no recorded trajectory");
    }
  }
  std::string text = "demo,t,x,y,z,vx,vy,vz,fx,fy,fz,tx,ty,tz,joint,aux\n";
  std::string line;
  for (std::size_t demo = 0; demo < episodes.size(); ++demo) {
    const auto& steps = episodes[demo].trajectory;
    for (std::size_t k = 0; k + 1 < steps.size(); ++k) {
      const Observation& o = steps[k].observation;
      line = std::to_string(demo);
      line += ',';
      Append(line, o.time.count());
      AppendVector(line, o.p_object_ee);
      AppendVector(line, steps[k].command);
      AppendVector(line, o.f_world_wrist);
      AppendVector(line, o.tau_world_wrist);
      line += ',';
      Append(line, o.object_joint);
      line += ',';
      Append(line, o.auxiliary_joint);
      line += '\n';
      text += line;
    }
  }
  WriteFileAtomically(path, text);
}

void WriteTrajectoryCsv(const std::filesystem::path& path,
                        const std::vector<EpisodeOutcome>& episodes) {
  std::string text =
      "episode,seed,step,t,x,y,z,world_x,world_y,world_z,fx,fy,fz,tx,ty,tz,"
      "joint,joint_velocity,aux,vx,vy,vz,status\n";
  std::string line;
  for (std::size_t e = 0; e < episodes.size(); ++e) {
    const auto& steps = episodes[e].trajectory;
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const Observation& o = steps[k].observation;
      line = std::to_string(e) + ',' + std::to_string(episodes[e].seed) + ',' +
             std::to_string(k) + ',';
      Append(line, o.time.count());
      AppendVector(line, o.p_object_ee);
      AppendVector(line, o.p_world_ee);
      AppendVector(line, o.f_world_wrist);
      AppendVector(line, o.tau_world_wrist);
      line += ',';
      Append(line, o.object_joint);
      line += ',';
      Append(line, o.object_joint_velocity);
      line += ',';
      Append(line, o.auxiliary_joint);
      AppendVector(line, steps[k].command);
      line += ',';
      line += k + 1 == steps.size() ? ToString(episodes[e].reason) : "running";
      line += '\n';
      text += line;
    }
  }
  WriteFileAtomically(path, text);
}

std::vector<Demonstration> ToDemonstrations(const std::vector<EpisodeOutcome>& episodes) {
  std::vector<Demonstration> demonstrations;
  for (const EpisodeOutcome& episode : episodes) {
    if (!episode.success() || episode.trajectory.size() < 3) continue;
    const int n = static_cast<int>(episode.trajectory.size()) - 1;
    Demonstration d;
    d.times.resize(n);
    d.positions.resize(n, 3);
    Eigen::MatrixXd velocities(n, 3);
    for (int i = 0; i < n; ++i) {
      const EpisodeStep& step = episode.trajectory[static_cast<std::size_t>(i)];
      d.times(i) = step.observation.time.count();
      d.positions.row(i) = step.observation.p_object_ee.transpose();
      velocities.row(i) = step.command.transpose();
    }
    d.velocities = std::move(velocities);
    demonstrations.push_back(std::move(d));
  }
  return demonstrations;
}

}  // namespace boptgmm
