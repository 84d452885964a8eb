// bopt-gmm quickstart: the whole first-run loop on synthetic data, in a second.

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <system_error>

#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/adapters/synthetic/synthetic_demos.h"
#include "boptgmm/application/fit_policy.h"
#include "boptgmm/domain/gmr.h"
#include "boptgmm/domain/rollout.h"
#include "boptgmm/domain/stability.h"
#include "cli.h"
#include "commands.h"
#include "settings_flags.h"

namespace boptgmm::cli {
namespace {

const CommandInfo kInfo{
    .name = "quickstart",
    .synopsis = "[--seed S] [--demos N] [--components K] [--out DIR]",
    .summary = "Generates N synthetic reaching demonstrations towards the origin of the object\n"
               "frame (written to DIR/demos.csv), fits a K-component policy (DIR/policy.json),\n"
               "prints its summary and stability, and rolls it out from the first demos'\n"
               "starts to show where it ends relative to the attractor.",
};

// EM settings for the quickstart: a few restarts make the result robust to
// an unlucky initialisation and still take milliseconds on this data.
constexpr int kQuickstartInits = 3;
// Central differences: backward ones lag by half a sample, which on these
// decelerating motions makes the policy overshoot the attractor (with
// backward differences about 3x as many roll-outs miss it, seeds 0-7).
constexpr VelocityEstimate kQuickstartVelocities = VelocityEstimate::kCentralDifference;

po::options_description Options() {
  po::options_description options("Options");
  options.add_options()
      ("seed", po::value<std::string>()->value_name("S")->default_value("0"),
       "seed of the demonstrations and of EM")
      ("demos", po::value<int>()->value_name("N")->default_value(10), "number of demonstrations");
  EmOptions defaults;
  FlagDeclarer flags(options);
  VisitEmField(defaults, flags, "", "components");
  options.add_options()
      ("out", po::value<std::string>()->value_name("DIR")->default_value("bopt-gmm-quickstart"),
       "directory for demos.csv and policy.json (created if missing)")
      ("rollouts", po::value<int>()->value_name("N")->default_value(3),
       "roll-outs from the first N demos' starts (at most --demos; default: 3 or fewer)");
  return options;
}

}  // namespace

int RunQuickstart(int argc, char** argv) {
  return RunGuarded(kInfo.name, [&] {
    const Invocation in = Parse(kInfo, Options(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    SyntheticDemoConfig demo_config;
    demo_config.num_demos = Get<int>(in, "demos");
    demo_config.seed = ParseSeed(Get<std::string>(in, "seed"), "--seed");
    FitPolicyOptions fit_options;
    const FlagReader flags(in);
    VisitEmField(fit_options.em, flags, "", "components");
    fit_options.em.n_init = kQuickstartInits;
    fit_options.training_rows.velocity_estimate = kQuickstartVelocities;
    fit_options.seed = demo_config.seed;
    // The default asks for 3 roll-outs, or one per demonstration when fewer.
    const int rollouts = in.values["rollouts"].defaulted()
                             ? std::min(Get<int>(in, "rollouts"), demo_config.num_demos)
                             : Get<int>(in, "rollouts");
    std::string why;
    if (!demo_config.IsValid(&why)) throw UsageError("--demos: " + why);
    if (!fit_options.IsValid(&why)) throw UsageError(why);
    // Roll-outs start from the demonstrations' first samples, one each.
    if (rollouts < 0 || rollouts > demo_config.num_demos) {
      throw UsageError("--rollouts must be in [0, " + std::to_string(demo_config.num_demos) +
                       "] (one per demonstration, --demos), got " + std::to_string(rollouts));
    }
    Logger log(std::cerr, in.log_level);

    const std::filesystem::path dir = Get<std::string>(in, "out");
    std::error_code ec;
    std::filesystem::create_directories(dir, ec);
    if (ec) throw FileAccessError(dir, "cannot create the directory: " + ec.message());
    const std::filesystem::path demos_path = dir / "demos.csv";
    const std::filesystem::path policy_path = dir / "policy.json";

    // 1. Synthetic demonstrations, stored as a demo CSV like recorded ones.
    const auto synthetic = MakeSyntheticDemoSource(demo_config);
    const std::vector<Demonstration> demos = synthetic->Load();
    MakeDemoCsvWriter({.path = demos_path})->Save(demos);
    std::cout << "demonstrations: " << demos.size()
              << " synthetic reaching motions towards the origin -> " << demos_path.string()
              << "\n";

    // 2. Fit from the file just written, exactly as `bopt-gmm fit` would.
    const auto csv = MakeDemoCsvReader({.path = demos_path});
    const auto store = MakeJsonPolicyStore({.path = policy_path});
    const FitPolicyResult result = FitPolicy(*csv, *store).Run(fit_options, CommandProvenance(in));
    const EmSummary& summary = result.summary();
    std::cout << "fit: " << fit_options.em.num_components << " components, "
              << result.document.fit.num_samples << " samples, " << summary.iterations
              << " iterations, " << (summary.converged ? "converged" : "not converged")
              << ", mean log-likelihood " << Format(summary.mean_log_likelihood) << ", BIC "
              << Format(summary.bic) << " -> " << policy_path.string() << "\n";

    // 3. Stability and roll-outs of the stored policy.
    const GmrPolicy policy(result.document.gmm);
    std::cout << StabilityLine(AnalyzeStability(policy)) << "\n";
    const RolloutOptions rollout_options{.dt = 0.01, .steps = 3000, .stop_speed = 1e-3};
    for (int i = 0; i < rollouts; ++i) {
      const Eigen::VectorXd start = demos[static_cast<std::size_t>(i)].positions.row(0).transpose();
      const RolloutResult rollout = Rollout(policy, start, rollout_options);
      const Eigen::VectorXd end = rollout.states.bottomRows(1).transpose();
      std::cout << "rollout " << i << ": start " << FormatVector(start, 3) << " m -> end "
                << FormatVector(end, 3) << " m, " << Format(1000.0 * end.norm(), 3)
                << " mm from the attractor after " << Format(rollout.steps_run * rollout_options.dt, 4)
                << " s\n";
    }
    std::cout << "next: bopt-gmm inspect --policy " << policy_path.string() << "\n";
    log.Info("quickstart done");
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
