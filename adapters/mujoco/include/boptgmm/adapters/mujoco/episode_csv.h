#pragma once
/// @file
/// CSV files of recorded episodes: demonstrations in the demo CSV format with
/// extra columns, and full per-step trajectories. (Generic file formats: they
/// belong with adapters/files and can move there unchanged.)

#include <filesystem>
#include <vector>

#include "boptgmm/application/episodes.h"
#include "boptgmm/domain/demonstration.h"

namespace boptgmm {

/// Writes successful recorded episodes as demonstrations, demo ids 0, 1, ...
/// in list order: header
/// `demo,t,x,y,z,vx,vy,vz,fx,fy,fz,tx,ty,tz,joint,aux` with the state
/// (p_object_ee, m), the commanded velocity (m/s, object frame), the wrist
/// wrench (N, N·m, world axes) and the object joints. The final observation
/// of each episode (which has no command) is not written. Numbers are
/// written in their shortest exact form; the file is replaced by
/// WriteFileAtomically (infrastructure/atomic_file.h).
/// @throws InvalidArgument when an outcome has no trajectory.
/// @throws FileWriteError (an ExternalError) when the file cannot be written;
///         the previous file is then left as it was.
void WriteDemonstrationCsv(const std::filesystem::path& path,
                           const std::vector<EpisodeOutcome>& episodes);

/// Writes every step of every episode: header
/// `episode,seed,step,t,x,y,z,world_x,world_y,world_z,fx,fy,fz,tx,ty,tz,`
/// `joint,joint_velocity,aux,vx,vy,vz,status`, where v is the command issued
/// after the observation and status is "running" except on each episode's
/// last row, which carries its end reason. Replaced as WriteDemonstrationCsv.
/// @throws FileWriteError (an ExternalError) when the file cannot be written.
void WriteTrajectoryCsv(const std::filesystem::path& path,
                        const std::vector<EpisodeOutcome>& episodes);

/// The demonstrations of successful recorded episodes, for fitting in
/// memory: times, p_object_ee and the commanded velocities.
std::vector<Demonstration> ToDemonstrations(const std::vector<EpisodeOutcome>& episodes);

}  // namespace boptgmm
