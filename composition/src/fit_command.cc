// bopt-gmm fit: demo CSV -> EM -> policy JSON.

#include <iostream>

#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/application/fit_policy.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "cli.h"
#include "commands.h"
#include "settings_flags.h"

namespace boptgmm::cli {
namespace {

const CommandInfo kInfo{
    .name = "fit",
    .synopsis = "--demos FILE --components K --out FILE [options]",
    .summary = "Fits a K-component full-covariance GMM over [s, ds/dt] to the demonstrations\n"
               "in FILE (demo CSV, see docs/file-formats.md) by EM and writes the policy\n"
               "JSON. Prints iterations, convergence, mean log-likelihood and BIC.",
};

// The fit's field list: the EM options, how velocities are estimated and
// the seed.
template <typename Archive>
void VisitFitFields(FitPolicyOptions& options, Archive& archive) {
  VisitEmFields(options.em, archive, "");
  VisitTrainingRowFields(options.training_rows, archive, "");
  archive(FieldInfo{.flag = "seed", .value_name = "S",
                    .help = "seed of EM's k-means++ initialisation"},
          &options.seed);
}

po::options_description Options() {
  po::options_description options("Options");
  options.add_options()
      ("demos", po::value<std::string>()->value_name("FILE")->required(),
       "demonstrations (CSV: demo,t,x,y,z[,vx,vy,vz])")
      ("out", po::value<std::string>()->value_name("FILE")->required(), "policy JSON to write");
  FitPolicyOptions defaults;
  FlagDeclarer flags(options, {"components"});
  VisitFitFields(defaults, flags);
  options.add_options()
      ("format", po::value<std::string>()->value_name("FMT")->default_value("text"),
       "output: text or json");
  return options;
}

FitPolicyOptions ToFitOptions(const Invocation& in) {
  FitPolicyOptions options;
  const FlagReader flags(in);
  VisitFitFields(options, flags);
  std::string why;
  if (!options.IsValid(&why)) throw UsageError(why);
  return options;
}

}  // namespace

int RunFit(int argc, char** argv) {
  return RunGuarded(kInfo.name, [&] {
    const Invocation in = Parse(kInfo, Options(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    const FitPolicyOptions options = ToFitOptions(in);
    const bool json = IsJsonFormat(Get<std::string>(in, "format"));
    Logger log(std::cerr, in.log_level);

    // Wiring: CSV demonstrations in, JSON policy out.
    const std::string demos_path = Get<std::string>(in, "demos");
    const std::string out_path = Get<std::string>(in, "out");
    CheckOutputTarget("--out", out_path, {{"--demos", demos_path}});
    const auto demos = MakeDemoCsvReader({.path = demos_path});
    const auto store = MakeJsonPolicyStore({.path = out_path});
    log.Info("fitting " + std::to_string(options.em.num_components) + " components to " +
             demos_path);
    const FitPolicyResult result =
        FitPolicy(*demos, *store)
            .Run(options, CommandProvenance(in));
    const EmSummary& summary = result.summary();
    const FitRecord& fit = result.document.fit;
    log.Info("wrote " + out_path);
    if (!summary.converged) {
      log.Warning("EM did not converge within " + std::to_string(options.em.max_iter) +
                  " iterations; consider raising --max-iter");
    }

    if (json) {
      JsonOut out;
      out.BeginObject()
          .Key("iterations").Integer(summary.iterations)
          .Key("converged").Bool(summary.converged)
          .Key("mean_log_likelihood").Number(summary.mean_log_likelihood)
          .Key("bic").Number(summary.bic)
          .Key("aic").Number(summary.aic)
          .Key("best_init").Integer(summary.best_init)
          .Key("num_components").Integer(options.em.num_components)
          .Key("num_demonstrations").Integer(fit.num_demonstrations)
          .Key("num_samples").Integer(fit.num_samples)
          .Key("seed").Unsigned(options.seed)
          .Key("demos").String(demos_path)
          .Key("policy").String(out_path)
          .EndObject();
      std::cout << out.str() << "\n";
    } else {
      std::cout << "fitted " << options.em.num_components << " components to "
                << fit.num_samples << " samples from " << fit.num_demonstrations
                << " demonstrations in " << demos_path << "\n"
                << "iterations: " << summary.iterations << "\n"
                << "converged: " << (summary.converged ? "yes" : "no") << "\n"
                << "mean log-likelihood: " << Format(summary.mean_log_likelihood, 8) << "\n"
                << "BIC: " << Format(summary.bic, 8) << "\n"
                << "policy: " << out_path << "\n";
    }
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
