// bopt-gmm demos: scripted demonstrations of a simulated task -> demo CSV.

#include <iostream>
#include <string>
#include <vector>

#include "boptgmm/adapters/mujoco/episode_csv.h"
#include "boptgmm/adapters/mujoco/mujoco_tasks.h"
#include "boptgmm/application/episodes.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "cli.h"
#include "settings_flags.h"
#include "simulation_commands.h"

namespace boptgmm::cli {
namespace {

const CommandInfo kInfo{
    .name = "demos",
    .synopsis = "--task T --count N --seed S --out FILE [options]",
    .summary =
        "Records N successful demonstrations of a simulated task (hatch, drawer, door) by a\n"
        "scripted teleoperator (waypoints, human-like jitter and timing, 30 Hz). Writes the\n"
        "demo CSV: demo,t,x,y,z (end effector in the object frame, m), vx,vy,vz (commanded\n"
        "velocity, m/s), then fx,fy,fz,tx,ty,tz (wrist wrench, world axes) and joint,aux\n"
        "(object joints). Episode i uses seed DeriveSeed(S, i); failed episodes are skipped.",
};

// Recording takes about 13 ms of CPU per drawer demonstration (100 in 1.3 s
// user time); the bound keeps a typo from starting a silent job of hours.
FieldInfo CountField() {
  return FieldInfo{.flag = "count", .value_name = "N", .help = "demonstrations to record",
                   .minimum = 1, .maximum = 1000};
}
constexpr int kDefaultCount = 10;

po::options_description Options() {
  po::options_description options("Options");
  options.add_options()
      ("task", po::value<std::string>()->value_name("T")->required(), "hatch, drawer or door");
  FlagDeclarer flags(options);
  flags(CountField(), &kDefaultCount);
  options.add_options()
      ("seed", po::value<std::string>()->value_name("S")->default_value("0"), "run seed")
      ("out", po::value<std::string>()->value_name("FILE")->required(), "demo CSV to write")
      ("model", po::value<std::string>()->value_name("FILE"),
       "MJCF model to load instead of the shipped one");
  return options;
}

}  // namespace

int RunDemos(int argc, char** argv) {
  return RunGuarded(kInfo.name, [&] {
    const Invocation in = Parse(kInfo, Options(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    Logger log(std::cerr, in.log_level);
    int count = kDefaultCount;
    const FlagReader flags(in);
    flags(CountField(), &count);
    const std::uint64_t seed = ParseSeed(Get<std::string>(in, "seed"), "--seed");

    MujocoEnvironmentConfig config;
    try {
      config.task = DefaultTaskParameters(Get<std::string>(in, "task"));
    } catch (const InvalidArgument& e) {
      throw UsageError(std::string("--task: ") + e.what());
    }
    if (in.values.count("model")) config.model_path = Get<std::string>(in, "model");
    // Checked before the recording, not after it.
    const std::string out = Get<std::string>(in, "out");
    std::vector<ProtectedInput> inputs;
    if (in.values.count("model")) inputs.push_back({"--model", Get<std::string>(in, "model")});
    CheckOutputTarget("--out", out, inputs);
    const auto factory = MakeMujocoEnvironmentFactory(config);
    const auto environment = factory->Create();
    const auto demonstrator = MakeScriptedDemonstrator(config.task);

    int attempts = 0;
    const std::vector<EpisodeOutcome> recorded =
        RecordSuccessfulEpisodes(*environment, *demonstrator, count, seed, &attempts);
    WriteDemonstrationCsv(out, recorded);
    log.Info("wrote " + std::to_string(count) + " " + config.task.name + " demonstrations (" +
             std::to_string(attempts) + " attempts) to " + out);
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
