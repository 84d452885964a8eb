// bopt-gmm inspect: what a policy file holds and whether it is provably stable.

#include <iostream>
#include <sstream>

#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/application/inspect_policy.h"
#include "cli.h"
#include "commands.h"

namespace boptgmm::cli {
namespace {

const CommandInfo kInfo{
    .name = "inspect",
    .synopsis = "--policy FILE [--format text|json]",
    .summary = "Prints the policy's component weights and means, how it was fitted, and its\n"
               "stability report: whether every component's A_k + A_k^T is negative definite\n"
               "(A_k = Sigma_ds,s Sigma_s^-1), which proves convergence to the attractor.",
};

po::options_description Options() {
  po::options_description options("Options");
  options.add_options()
      ("policy", po::value<std::string>()->value_name("FILE")->required(), "policy JSON")
      ("format", po::value<std::string>()->value_name("FMT")->default_value("text"),
       "output: text or json");
  return options;
}

// A policy not fitted by `fit` (e.g. exported from an optimisation run) has
// an empty fit record; say so instead of printing zeros.
std::string FitLine(const FitRecord& fit) {
  if (fit.num_samples == 0) return "fit: none recorded (not fitted by `bopt-gmm fit`; see provenance)\n";
  std::ostringstream out;
  out << "fit: " << fit.summary.iterations << " iterations, "
      << (fit.summary.converged ? "converged" : "not converged") << ", mean log-likelihood "
      << Format(fit.summary.mean_log_likelihood) << ", BIC " << Format(fit.summary.bic) << " ("
      << fit.num_samples << " samples from " << fit.num_demonstrations << " demonstrations)\n";
  return out.str();
}

void PrintText(const std::string& path, const PolicyInspection& inspection) {
  const Gmm& gmm = inspection.document.gmm;
  const FitRecord& fit = inspection.document.fit;
  const Provenance& provenance = inspection.document.provenance;
  std::ostringstream out;
  out << "policy: " << path << "\n"
      << "components: " << gmm.num_components() << ", state dimension: " << gmm.state_dim()
      << "\n"
      << FitLine(fit)
      << "provenance: bopt-gmm " << provenance.software_version << ", created "
      << provenance.created_utc << ", demos " << provenance.demo_file << ", seed "
      << provenance.seed << "\n"
      << "command: " << provenance.command << "\n"
      << "component  weight    mean s (m)                    mean ds/dt (m/s)              "
         "max eig(A+A^T)\n";
  for (int k = 0; k < gmm.num_components(); ++k) {
    const ComponentStability& c = inspection.stability.components[static_cast<std::size_t>(k)];
    std::string row = std::to_string(k);
    row.resize(11, ' ');
    std::string weight = Format(gmm.weights()(k), 4);
    weight.resize(10, ' ');
    std::string position = FormatVector(gmm.StateMean(k), 3);
    position.resize(std::max<std::size_t>(position.size() + 1, 30), ' ');
    std::string velocity = FormatVector(gmm.VelocityMean(k), 3);
    velocity.resize(std::max<std::size_t>(velocity.size() + 1, 30), ' ');
    out << row << weight << position << velocity << Format(c.max_symmetric_eigenvalue, 4)
        << (c.negative_definite ? "" : "  (not negative definite)") << "\n";
  }
  out << StabilityLine(inspection.stability) << "\n";
  std::cout << out.str();
}

void PrintJson(const std::string& path, const PolicyInspection& inspection) {
  const Gmm& gmm = inspection.document.gmm;
  const FitRecord& fit = inspection.document.fit;
  const Provenance& provenance = inspection.document.provenance;
  JsonOut out;
  out.BeginObject()
      .Key("policy").String(path)
      .Key("state_dim").Integer(gmm.state_dim())
      .Key("num_components").Integer(gmm.num_components())
      .Key("weights").NumberArray(gmm.weights());
  out.Key("means").BeginArray();
  for (const Eigen::VectorXd& mean : gmm.means()) out.NumberArray(mean);
  out.EndArray();
  out.Key("stability").BeginObject()
      .Key("all_negative_definite").Bool(inspection.stability.all_negative_definite)
      .Key("components").BeginArray();
  for (const ComponentStability& c : inspection.stability.components) {
    out.BeginObject()
        .Key("max_symmetric_eigenvalue").Number(c.max_symmetric_eigenvalue)
        .Key("negative_definite").Bool(c.negative_definite)
        .EndObject();
  }
  out.EndArray().EndObject();
  out.Key("fit").BeginObject()
      .Key("iterations").Integer(fit.summary.iterations)
      .Key("converged").Bool(fit.summary.converged)
      .Key("mean_log_likelihood").Number(fit.summary.mean_log_likelihood)
      .Key("bic").Number(fit.summary.bic)
      .Key("aic").Number(fit.summary.aic)
      .Key("num_demonstrations").Integer(fit.num_demonstrations)
      .Key("num_samples").Integer(fit.num_samples)
      .EndObject();
  out.Key("provenance").BeginObject()
      .Key("software_version").String(provenance.software_version)
      .Key("created_utc").String(provenance.created_utc)
      .Key("demo_file").String(provenance.demo_file)
      .Key("seed").Unsigned(provenance.seed)
      .Key("command").String(provenance.command)
      .EndObject();
  out.EndObject();
  std::cout << out.str() << "\n";
}

}  // namespace

int RunInspect(int argc, char** argv) {
  return RunGuarded(kInfo.name, [&] {
    const Invocation in = Parse(kInfo, Options(), argc, argv);
    if (in.help_printed) return kExitSuccess;
    const bool json = IsJsonFormat(Get<std::string>(in, "format"));
    const std::string path = Get<std::string>(in, "policy");
    const auto store = MakeJsonPolicyStore({.path = path});
    const PolicyInspection inspection = InspectPolicy(*store).Run();
    if (json) {
      PrintJson(path, inspection);
    } else {
      PrintText(path, inspection);
    }
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
