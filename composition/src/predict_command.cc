// bopt-gmm predict: policy JSON + point CSV -> velocity CSV.

#include <iostream>
#include <memory>
#include <string>

#include "boptgmm/adapters/files/point_csv.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/application/predict_velocities.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "cli.h"
#include "commands.h"

namespace boptgmm::cli {
namespace {

const CommandInfo kInfo{
    .name = "predict",
    .synopsis = "--policy FILE --input FILE [--output FILE]",
    .summary = "Evaluates the policy's velocity ds/dt = f(s) by Gaussian mixture regression at\n"
               "every point of the input CSV (a header such as x,y,z, then one state per row,\n"
               "metres, object frame) and writes a CSV with header vx,vy,vz, one row per input\n"
               "row, every number exact (it reads back to the same double).",
};

po::options_description Options() {
  po::options_description options("Options");
  options.add_options()
      ("policy", po::value<std::string>()->value_name("FILE")->required(), "policy JSON")
      ("input", po::value<std::string>()->value_name("FILE")->required(), "points CSV")
      ("output", po::value<std::string>()->value_name("FILE"),
       "velocities CSV to write (default: standard output)");
  return options;
}

}  // namespace

int RunPredict(int argc, char** argv) {
  return RunGuarded(kInfo.name, [&] {
    const Invocation in = Parse(kInfo, Options(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    Logger log(std::cerr, in.log_level);

    const std::string policy = Get<std::string>(in, "policy");
    const std::string input = Get<std::string>(in, "input");
    if (in.values.count("output")) {
      CheckOutputTarget("--output", Get<std::string>(in, "output"),
                        {{"--policy", policy}, {"--input", input}});
    }
    const auto store = MakeJsonPolicyStore({.path = policy});
    const auto points = MakePointCsvReader({.path = input});
    const std::unique_ptr<VelocitySink> sink =
        in.values.count("output")
            ? MakeVelocityCsvWriter({.path = Get<std::string>(in, "output")})
            : MakeVelocityCsvStreamWriter(std::cout, "<stdout>");
    const PredictionSummary summary = PredictVelocities(*store, *points, *sink).Run();

    log.Info("evaluated " + std::to_string(summary.num_points) + " points -> " +
             sink->Describe());
    if (summary.num_nearest_component_fallbacks > 0) {
      log.Warning(std::to_string(summary.num_nearest_component_fallbacks) +
                  " points were so far from every component that the nearest one was used");
    }
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
