// Runs the real bopt-gmm binary in a temporary directory and checks exit
// codes, messages and files, and that predict's output equals in-process GMR
// evaluation of the stored policy bit for bit.

#include <charconv>
#include <cstdlib>
#include <sstream>
#include <string>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "adapters/scratch_mount.h"
#include "adapters/temp_dir.h"
#include "integration/run_cli.h"
#include "support/numeric_csv.h"
#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/policy_json.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/gmr.h"

namespace boptgmm {
namespace {

using testing::ReadText;
using testing::TempDir;
using testing::WriteText;

using testing::CheckFails;
using testing::CountLines;
using Outcome = testing::CliOutcome;

Outcome Run(const TempDir& dir, const std::string& args) { return testing::RunCli(dir, args); }

// Quickstart's demos, shared by the fit/predict/inspect cases.
void MakeDemos(const TempDir& dir) {
  const Outcome quickstart = Run(dir, "quickstart --out qs --demos 6 --seed 3");
  REQUIRE(quickstart.exit_code == 0);
}

TEST_CASE("quickstart writes demos and a policy and reports roll-outs", "[integration][cli]") {
  TempDir dir;
  const Outcome outcome = Run(dir, "quickstart");
  INFO(outcome.out << outcome.err);
  REQUIRE(outcome.exit_code == 0);
  CHECK(outcome.err.empty());
  const std::filesystem::path out_dir = dir / "bopt-gmm-quickstart";
  REQUIRE(std::filesystem::exists(out_dir / "demos.csv"));
  REQUIRE(std::filesystem::exists(out_dir / "policy.json"));
  CHECK(MakeDemoCsvReader({.path = out_dir / "demos.csv"})->Load().size() == 10);
  const PolicyDocument policy = MakeJsonPolicyStore({.path = out_dir / "policy.json"})->Load();
  CHECK(policy.gmm.num_components() == 5);
  CHECK(policy.provenance.seed == 0);
  CHECK(policy.provenance.demo_file == (std::filesystem::path("bopt-gmm-quickstart") / "demos.csv").string());
  CHECK(outcome.out.find("\nstability: ") != std::string::npos);
  CHECK(outcome.out.find("\nrollout 0: start (") != std::string::npos);
  CHECK(outcome.out.find("\nrollout 2: start (") != std::string::npos);
  CHECK(outcome.out.find("mm from the attractor") != std::string::npos);

  // The same seed in another directory gives the same policy, bit for bit.
  const Outcome again = Run(dir, "quickstart --out second");
  REQUIRE(again.exit_code == 0);
  CHECK(MakeJsonPolicyStore({.path = dir / "second" / "policy.json"})->Load().gmm == policy.gmm);
  CHECK(ReadText(dir / "second" / "demos.csv") == ReadText(out_dir / "demos.csv"));
}

TEST_CASE("fit then predict equals in-process GMR of the stored policy, bit for bit",
          "[integration][cli]") {
  TempDir dir;
  MakeDemos(dir);
  const Outcome fit = Run(dir, "fit --demos qs/demos.csv --components 3 --seed 5 --out p.json");
  INFO(fit.err);
  REQUIRE(fit.exit_code == 0);
  CHECK(fit.out.find("iterations: ") != std::string::npos);
  CHECK(fit.out.find("converged: ") != std::string::npos);
  CHECK(fit.out.find("mean log-likelihood: ") != std::string::npos);
  CHECK(fit.out.find("BIC: ") != std::string::npos);

  // Demo points, points between them and far away ones.
  std::string points = "x,y,z\n";
  const std::vector<Demonstration> demos = MakeDemoCsvReader({.path = dir / "qs/demos.csv"})->Load();
  for (const Demonstration& demo : demos) {
    for (Eigen::Index i = 0; i < demo.positions.rows(); i += 7) {
      std::ostringstream row;
      row.precision(17);
      row << demo.positions(i, 0) << "," << demo.positions(i, 1) << ","
          << demo.positions(i, 2) * 1.1 << "\n";
      points += row.str();
    }
  }
  points += "5,-5,5\n-0.3,0.0,1e-3\n";
  WriteText(dir / "points.csv", points);
  const int num_points = CountLines(points) - 1;

  const Outcome to_file = Run(dir, "predict --policy p.json --input points.csv --output v.csv");
  REQUIRE(to_file.exit_code == 0);
  CHECK(to_file.out.empty());
  const Outcome to_stdout = Run(dir, "predict --policy p.json --input points.csv");
  REQUIRE(to_stdout.exit_code == 0);
  CHECK(to_stdout.out == ReadText(dir / "v.csv"));

  std::string header;
  const Eigen::MatrixXd velocities = testing::ParseNumericCsv(to_stdout.out, &header);
  CHECK(header == "vx,vy,vz");
  REQUIRE(velocities.rows() == num_points);
  REQUIRE(velocities.cols() == 3);
  const Eigen::MatrixXd inputs = [&] {
    std::string h;
    return testing::ParseNumericCsv(points, &h);
  }();
  REQUIRE(inputs.cols() == 3);
  const GmrPolicy policy(MakeJsonPolicyStore({.path = dir / "p.json"})->Load().gmm);
  GmrWorkspace workspace = policy.MakeWorkspace();
  Eigen::VectorXd expected(3);
  int mismatches = 0;
  for (Eigen::Index i = 0; i < inputs.rows(); ++i) {
    const Eigen::VectorXd s = inputs.row(i).transpose();
    (void)policy.Evaluate(s, workspace, expected);
    for (int c = 0; c < 3; ++c) {
      if (!BitEqual(velocities(i, c), expected(c))) ++mismatches;
    }
  }
  CHECK(mismatches == 0);
}

TEST_CASE("fit with json format prints one object with the summary keys", "[integration][cli]") {
  TempDir dir;
  MakeDemos(dir);
  const Outcome fit =
      Run(dir, "fit --demos qs/demos.csv --components 2 --out p.json --format json --n-init 2");
  REQUIRE(fit.exit_code == 0);
  CHECK(CountLines(fit.out) == 1);
  const nlohmann::json j = nlohmann::json::parse(fit.out);
  REQUIRE(j.is_object());
  CHECK(j["iterations"].is_number_integer());
  CHECK(j["converged"].is_boolean());
  CHECK(j["mean_log_likelihood"].is_number());
  CHECK(j["bic"].is_number());
  const PolicyDocument stored = MakeJsonPolicyStore({.path = dir / "p.json"})->Load();
  CHECK(j["iterations"].get<int>() == stored.fit.summary.iterations);
  CHECK(j["mean_log_likelihood"].get<double>() == stored.fit.summary.mean_log_likelihood);
  CHECK(j["bic"].get<double>() == stored.fit.summary.bic);
  CHECK(stored.fit.options.n_init == 2);
  CHECK(stored.provenance.command ==
        "bopt-gmm fit --demos qs/demos.csv --components 2 --out p.json --format json --n-init 2");
}

TEST_CASE("inspect prints weights, means and the stability line", "[integration][cli]") {
  TempDir dir;
  MakeDemos(dir);
  REQUIRE(Run(dir, "fit --demos qs/demos.csv --components 3 --out p.json").exit_code == 0);
  const Outcome text = Run(dir, "inspect --policy p.json");
  REQUIRE(text.exit_code == 0);
  CHECK(text.out.find("components: 3, state dimension: 3") != std::string::npos);
  CHECK(text.out.find("\nstability: ") != std::string::npos);

  const Outcome json = Run(dir, "inspect --policy p.json --format json");
  REQUIRE(json.exit_code == 0);
  const nlohmann::json j = nlohmann::json::parse(json.out);
  CHECK(j["weights"].size() == 3);
  CHECK(j["means"].size() == 3);
  CHECK(j["means"][0].size() == 6);
  REQUIRE(j["stability"]["components"].size() == 3);
  const bool all = j["stability"]["all_negative_definite"].get<bool>();
  CHECK(text.out.find(all ? "stability: stable" : "stability: not guaranteed") !=
        std::string::npos);
}

TEST_CASE("help works for every command and no command is a usage error", "[integration][cli]") {
  TempDir dir;
  const Outcome top = Run(dir, "--help");
  CHECK(top.exit_code == 0);
  CHECK(top.out.find("usage: bopt-gmm <command>") != std::string::npos);
  for (const char* command : {"fit", "predict", "inspect", "quickstart"}) {
    INFO(command);
    const Outcome help = Run(dir, std::string(command) + " --help");
    CHECK(help.exit_code == 0);
    CHECK(help.out.rfind("usage: bopt-gmm " + std::string(command), 0) == 0);
    CHECK(help.out.find("--config") != std::string::npos);
  }
  const Outcome none = Run(dir, "");
  CHECK(none.exit_code == 2);
  const Outcome unknown = Run(dir, "frobnicate");
  CHECK(unknown.exit_code == 2);
  CHECK(unknown.err == "bopt-gmm: error: unknown command 'frobnicate' (see 'bopt-gmm --help')\n");
  const Outcome version = Run(dir, "--version");
  CHECK(version.exit_code == 0);
  CHECK(version.out.rfind("bopt-gmm ", 0) == 0);
}

TEST_CASE("bad flags exit 2 with one line", "[integration][cli]") {
  TempDir dir;
  MakeDemos(dir);
  const std::string fit = "fit --demos qs/demos.csv --out p.json ";
  CheckFails(Run(dir, fit + "--components 3 --bogus"), 2, "fit", "unrecognised option '--bogus'");
  CheckFails(Run(dir, "fit --demos qs/demos.csv --out p.json"), 2, "fit", "'--components' is required");
  CheckFails(Run(dir, fit + "--components three"), 2, "fit", "('three') for option '--components' is invalid");
  CheckFails(Run(dir, fit + "--components 0"), 2, "fit",
             "--components must be in [1, 10000], got 0");
  CheckFails(Run(dir, fit + "--components 3 --n-init 0"), 2, "fit",
             "--n-init must be in [1, 1000], got 0");
  CheckFails(Run(dir, fit + "--components 3 --tol 0"), 2, "fit", "--tol must be > 0, got 0");
  CheckFails(Run(dir, fit + "--components 3 --reg-covar -1"), 2, "fit",
             "--reg-covar must be >= 0, got -1");
  CheckFails(Run(dir, fit + "--components 3 --velocity-estimate forward"), 2, "fit",
             "--velocity-estimate must be backward or central, got 'forward'");
  CheckFails(Run(dir, fit + "--components 3 --seed -1"), 2, "fit", "--seed: '-1' is not an integer");
  CheckFails(Run(dir, fit + "--components 3 --tol nan"), 2, "fit", "--tol");
  CheckFails(Run(dir, fit + "--components 3 --format xml"), 2, "fit", "--format: 'xml' is not one of text, json");
  CheckFails(Run(dir, fit + "--components 3 extra"), 2, "fit", "positional");
  CheckFails(Run(dir, "inspect --policy"), 2, "inspect", "--policy");
  CheckFails(Run(dir, "quickstart --demos 0"), 2, "quickstart", "num_demos must be >= 1");
  CheckFails(Run(dir, "predict --policy p.json --input x.csv --log-level loud"), 2, "predict",
             "--log-level");
  CHECK_FALSE(std::filesystem::exists(dir / "p.json"));
}

TEST_CASE("bad input files exit 1 with one line naming file and position",
          "[integration][cli]") {
  TempDir dir;
  MakeDemos(dir);
  WriteText(dir / "bad.csv", "demo,t,x,y,z\n0,0,1,2,3\n0,0.1,1,oops,3\n");
  CheckFails(Run(dir, "fit --demos bad.csv --components 2 --out p.json"), 1, "fit",
             "bad.csv: line 3, column 4 (y): \"oops\" is not a finite number");
  CHECK_FALSE(std::filesystem::exists(dir / "p.json"));
  CheckFails(Run(dir, "fit --demos missing.csv --components 2 --out p.json"), 1, "fit",
             "missing.csv: cannot open for reading: No such file or directory");
  CheckFails(Run(dir, "inspect --policy none.json"), 1, "inspect", "none.json: cannot open");

  REQUIRE(Run(dir, "fit --demos qs/demos.csv --components 2 --out p.json").exit_code == 0);
  nlohmann::json j = nlohmann::json::parse(ReadText(dir / "p.json"));
  j["covariances"][1][2][3] = "oops";
  WriteText(dir / "broken.json", j.dump());
  CheckFails(Run(dir, "inspect --policy broken.json"), 1, "inspect",
             "broken.json: covariances[1][2][3]: expected a number, got a string");
  WriteText(dir / "syntax.json", "{\n  \"format\": \"bopt-gmm-policy\",\n  oops\n}\n");
  CheckFails(Run(dir, "predict --policy syntax.json --input x.csv"), 1, "predict",
             "syntax.json: line 3, column 3: JSON syntax error");

  WriteText(dir / "points.csv", "x,y,z\n1,2,3\n1,2\n");
  CheckFails(Run(dir, "predict --policy p.json --input points.csv"), 1, "predict",
             "points.csv: line 3, column 3 (z): missing field");
  WriteText(dir / "flat.csv", "x,y\n1,2\n");
  CheckFails(Run(dir, "predict --policy p.json --input flat.csv"), 1, "predict",
             "flat.csv: line 1: the header has 2 columns, the policy's state has 3");
  WriteText(dir / "file", "");
  WriteText(dir / "good.csv", "x,y,z\n0.1,0.2,0.3\n");
  CheckFails(Run(dir, "predict --policy p.json --input good.csv --output file/v.csv"), 1,
             "predict", "file/v.csv: cannot write: creating a temporary file in 'file' failed: Not a directory");
  CheckFails(Run(dir, "fit --demos qs/demos.csv --components 5000 --out p2.json"), 1, "fit",
             "fewer than the 5000 components");
}

TEST_CASE("a config file supplies options and flags override it", "[integration][cli]") {
  TempDir dir;
  MakeDemos(dir);
  WriteText(dir / "fit.cfg", "# a fit configuration\ndemos = qs/demos.csv\ncomponents = 3\nseed = 9\nout = from-config.json\n");
  const Outcome from_file = Run(dir, "fit --config fit.cfg");
  INFO(from_file.err);
  REQUIRE(from_file.exit_code == 0);
  const PolicyDocument a = MakeJsonPolicyStore({.path = dir / "from-config.json"})->Load();
  CHECK(a.gmm.num_components() == 3);
  CHECK(a.provenance.seed == 9);

  const Outcome overridden = Run(dir, "fit --config fit.cfg --components 2 --out flags.json");
  REQUIRE(overridden.exit_code == 0);
  const PolicyDocument b = MakeJsonPolicyStore({.path = dir / "flags.json"})->Load();
  CHECK(b.gmm.num_components() == 2);
  CHECK(b.provenance.seed == 9);

  WriteText(dir / "typo.cfg", "componets = 3\n");
  CheckFails(Run(dir, "fit --config typo.cfg"), 2, "fit", "config file typo.cfg: ");
  CheckFails(Run(dir, "fit --config absent.cfg"), 1, "fit", "absent.cfg: cannot open the config file");
  WriteText(dir / "quick.cfg", "demos = 4\ncomponents = 2\nrollouts = 1\n");
  const Outcome quick = Run(dir, "quickstart --config quick.cfg --out q");
  REQUIRE(quick.exit_code == 0);
  CHECK(MakeDemoCsvReader({.path = dir / "q" / "demos.csv"})->Load().size() == 4);
  CHECK(quick.out.find("rollout 0:") != std::string::npos);
  CHECK(quick.out.find("rollout 1:") == std::string::npos);
}

TEST_CASE("predict refuses a point whose velocity overflows, naming the input row",
          "[integration][cli]") {
  TempDir dir;
  // The default quickstart policy: its A_k s + b_k overflows at z = -1.79e308
  // (every Mahalanobis distance overflows first, so GMR follows the nearest
  // component and reports kNearestComponentFallback, not an error).
  REQUIRE(Run(dir, "quickstart --out qs --rollouts 1").exit_code == 0);
  WriteText(dir / "far.csv", "x,y,z\n0.1,0.2,0.3\n\n0,0,-1.79e308\n");
  WriteText(dir / "v.csv", "old\n");
  const Outcome far = Run(dir, "predict --policy qs/policy.json --input far.csv --output v.csv");
  CheckFails(far, 1, "predict",
             "far.csv: data row 2: the policy's velocity at [0, 0, -1.79e+308] is not finite "
             "([-inf, ");
  CHECK(far.err.find("the point is outside the policy's numerical range") != std::string::npos);
  // Nothing written: the old output stands, on stdout nothing appears.
  CHECK(ReadText(dir / "v.csv") == "old\n");
  const Outcome to_stdout = Run(dir, "predict --policy qs/policy.json --input far.csv");
  CheckFails(to_stdout, 1, "predict", "far.csv: data row 2: ");
  CHECK(to_stdout.out.empty());
  CHECK(testing::TemporaryFiles(dir.path()).empty());
}

TEST_CASE("predict and fit refuse an output that would destroy an input or a database",
          "[integration][cli]") {
  TempDir dir;
  MakeDemos(dir);
  REQUIRE(Run(dir, "fit --demos qs/demos.csv --components 2 --out p.json").exit_code == 0);
  WriteText(dir / "points.csv", "x,y,z\n0.1,0.2,0.3\n");
  const std::string policy = ReadText(dir / "p.json");
  const std::string points = ReadText(dir / "points.csv");
  std::filesystem::create_symlink("p.json", dir / "link.json");
  const std::string database = std::string("SQLite format 3\0", 16) + "rest of a database";
  WriteText(dir / "runs.db", database);

  CheckFails(Run(dir, "predict --policy p.json --input points.csv --output ./p.json"), 1,
             "predict", "./p.json: cannot be the --output output: it is the file read by --policy "
                        "(p.json); choose another file");
  CheckFails(Run(dir, "predict --policy link.json --input points.csv --output p.json"), 1,
             "predict", "it is the file read by --policy (link.json)");
  CheckFails(Run(dir, "predict --policy p.json --input points.csv --output points.csv"), 1,
             "predict", "it is the file read by --input (points.csv)");
  CheckFails(Run(dir, "predict --policy p.json --input points.csv --output runs.db"), 1,
             "predict", "runs.db: cannot be the --output output: it is an SQLite database");
  CheckFails(Run(dir, "predict --policy p.json --input points.csv --output qs"), 1, "predict",
             "qs: cannot be the --output output: it is a directory");
  CheckFails(Run(dir, "fit --demos qs/demos.csv --components 2 --out runs.db"), 1, "fit",
             "runs.db: cannot be the --out output: it is an SQLite database");
  const std::string demos = ReadText(dir / "qs" / "demos.csv");
  CheckFails(Run(dir, "fit --demos qs/demos.csv --components 2 --out ./qs/../qs/demos.csv"), 1,
             "fit", "cannot be the --out output: it is the file read by --demos");
  CHECK(ReadText(dir / "qs" / "demos.csv") == demos);
  CHECK(ReadText(dir / "p.json") == policy);
  CHECK(ReadText(dir / "points.csv") == points);
  CHECK(ReadText(dir / "runs.db") == database);
  CHECK(std::filesystem::is_symlink(dir / "link.json"));
  CHECK(testing::TemporaryFiles(dir.path()).empty());
}

TEST_CASE("a numerical fit failure names the demonstrations file", "[integration][cli]") {
  TempDir dir;
  // Every sample the same: each covariance is exactly zero without regularisation.
  WriteText(dir / "still.csv", "demo,t,x,y,z\n0,0,1,1,1\n0,1,1,1,1\n0,2,1,1,1\n0,3,1,1,1\n");
  const Outcome fit = Run(dir, "fit --demos still.csv --components 1 --reg-covar 0 --out p.json");
  CheckFails(fit, 1, "fit", "bopt-gmm fit: error: still.csv: ");
  CHECK_FALSE(std::filesystem::exists(dir / "p.json"));
}

// demos --out and evaluate --trajectories are written by the MuJoCo adapter
// through the same helper as every other file; these cases check that path.
TEST_CASE("demos --out and evaluate --trajectories fail cleanly and leave no temporary",
          "[integration][cli]") {
  TempDir dir;
  std::filesystem::create_directory(dir / "taken");
  CheckFails(Run(dir, "demos --task drawer --count 1 --seed 1 --out taken"), 1, "demos",
             "taken: cannot be the --out output: it is a directory");
  const std::string database = std::string("SQLite format 3\0", 16) + "pages";
  WriteText(dir / "runs.db", database);
  CheckFails(Run(dir, "demos --task drawer --count 1 --seed 1 --out runs.db"), 1, "demos",
             "runs.db: cannot be the --out output: it is an SQLite database");
  CHECK(ReadText(dir / "runs.db") == database);

  MakeDemos(dir);
  REQUIRE(Run(dir, "fit --demos qs/demos.csv --components 2 --out p.json").exit_code == 0);
  CheckFails(Run(dir, "evaluate --policy p.json --task hatch --episodes 1 --trajectories taken"), 1,
             "evaluate", "taken: cannot be the --trajectories output: it is a directory");
  CheckFails(Run(dir, "evaluate --policy p.json --task hatch --episodes 1 --trajectories p.json"),
             1, "evaluate", "it is the file read by --policy (p.json)");
  CHECK(testing::TemporaryFiles(dir.path()).empty());

  SECTION("on a full disk the message gives the reason and the old file stays") {
    testing::ScratchMount small(dir / "small", 1 << 14);
    if (!small.mounted()) {
      WARN("skipped: " << small.why());
      return;
    }
    WriteText(dir / "small" / "d.csv", "old\n");
    WriteText(dir / "small" / "t.csv", "old\n");
    CheckFails(Run(dir, "demos --task drawer --count 2 --seed 1 --out small/d.csv"), 1, "demos",
               "small/d.csv: cannot write: No space left on device");
    CheckFails(Run(dir, "evaluate --policy p.json --task hatch --episodes 1 "
                        "--trajectories small/t.csv"),
               1, "evaluate", "small/t.csv: cannot write: No space left on device");
    CHECK(ReadText(dir / "small" / "d.csv") == "old\n");
    CHECK(ReadText(dir / "small" / "t.csv") == "old\n");
    CHECK(testing::TemporaryFiles(dir / "small").empty());
  }
}

TEST_CASE("a config path that is a directory is refused, like one that cannot be opened",
          "[integration][cli]") {
  TempDir dir;
  std::filesystem::create_directory(dir / "settings");
  CheckFails(Run(dir, "fit --config settings"), 1, "fit",
             "settings: cannot open the config file: it is a directory");
  // optimize stops before anything starts: no database, no run.
  CheckFails(Run(dir, "optimize --config settings"), 1, "optimize",
             "settings: cannot open the config file: it is a directory");
  CHECK_FALSE(std::filesystem::exists(dir / "runs.db"));
  CheckFails(Run(dir, "optimize --config absent.cfg"), 1, "optimize",
             "absent.cfg: cannot open the config file");
}

TEST_CASE("counts are bounded, and every range error names the flag as typed",
          "[integration][cli]") {
  TempDir dir;
  CheckFails(Run(dir, "optimize --demo-count 100000000"), 2, "optimize",
             "--demo-count must be in [1, 1000], got 100000000");
  CheckFails(Run(dir, "optimize --components 0"), 2, "optimize",
             "--components must be in [1, 10000], got 0");
  CheckFails(Run(dir, "optimize --episodes 0"), 2, "optimize",
             "--episodes must be in [1, 1000000], got 0");
  CheckFails(Run(dir, "optimize --eval-episodes 20000"), 2, "optimize",
             "--eval-episodes must be in [1, 10000], got 20000");
  CheckFails(Run(dir, "optimize --deep-eval-episodes 0"), 2, "optimize",
             "--deep-eval-episodes must be in [1, 100000], got 0");
  CheckFails(Run(dir, "optimize --online-eval-interval 0"), 2, "optimize",
             "--online-eval-interval must be in [1, 100000], got 0");
  CheckFails(Run(dir, "optimize --n-init 5000"), 2, "optimize",
             "--n-init must be in [1, 1000], got 5000");
  CheckFails(Run(dir, "optimize --confidence 1"), 2, "optimize",
             "--confidence must be in (0, 1), got 1");
  CheckFails(Run(dir, "optimize --target 0"), 2, "optimize", "--target must be in (0, 1], got 0");
  CheckFails(Run(dir, "optimize --prior-strength 0"), 2, "optimize",
             "--prior-strength must be > 0, got 0");
  CheckFails(Run(dir, "optimize --sigma nan"), 2, "optimize", "--sigma: nan is not finite");
  CheckFails(Run(dir, "optimize --sigma 1.5"), 2, "optimize",
             "--sigma must be < 1 with eig or rank1 in --update");
  CheckFails(Run(dir, "optimize --episodes 4"), 2, "optimize",
             "--episodes 4 is below one trial of --eval-episodes 8");
  CheckFails(Run(dir, "optimize --block diagonal"), 2, "optimize",
             "--block must be state or cross, got 'diagonal'");
  CheckFails(Run(dir, "optimize --strategy smac-exact"), 2, "optimize",
             "--strategy must be smac or random, got 'smac-exact'");
  CheckFails(Run(dir, "optimize --seed -1"), 2, "optimize", "--seed: '-1' is not an integer");
  CheckFails(Run(dir, "demos --task drawer --count 100000000 --out d.csv"), 2, "demos",
             "--count must be in [1, 1000], got 100000000");
  // A config file's values are checked the same way.
  WriteText(dir / "big.cfg", "demo-count = 5000\n");
  CheckFails(Run(dir, "optimize --config big.cfg"), 2, "optimize",
             "--demo-count must be in [1, 1000], got 5000");
  CHECK_FALSE(std::filesystem::exists(dir / "runs.db"));
  CHECK_FALSE(std::filesystem::exists(dir / "d.csv"));
}

TEST_CASE("help shows defaults as people write them", "[integration][cli]") {
  TempDir dir;
  const Outcome optimize = Run(dir, "optimize --help");
  REQUIRE(optimize.exit_code == 0);
  for (const char* shown : {"--reg-covar R (=1e-06)", "--weight-bound W (=0.1)",
                            "--mean-bound M (=0.05)", "--sigma S (=0.1)",
                            "--confidence C (=0.95)", "--prior-strength E (=16)",
                            "--episodes N (=500)", "--strategy S (=smac)",
                            "--update OPS (=means+eig)", "--block B (=cross)",
                            "--demo-count N (=10)", "--seed S (=0)"}) {
    INFO(shown);
    CHECK(optimize.out.find(shown) != std::string::npos);
  }
  CHECK(optimize.out.find("0000000") == std::string::npos);
  CHECK(optimize.out.find("in [1, 1000]") != std::string::npos);
  const Outcome fit = Run(dir, "fit --help");
  REQUIRE(fit.exit_code == 0);
  CHECK(fit.out.find("--tol T (=0.001)") != std::string::npos);
  CHECK(fit.out.find("--reg-covar R (=1e-06)") != std::string::npos);
  CHECK(fit.out.find("0000000") == std::string::npos);
}

TEST_CASE("quickstart runs every roll-out asked for or refuses the count",
          "[integration][cli]") {
  TempDir dir;
  CheckFails(Run(dir, "quickstart --rollouts 100"), 2, "quickstart",
             "--rollouts must be in [0, 10] (one per demonstration, --demos), got 100");
  CHECK_FALSE(std::filesystem::exists(dir / "bopt-gmm-quickstart"));
  const Outcome twelve = Run(dir, "quickstart --demos 12 --rollouts 12 --out q12");
  INFO(twelve.err);
  REQUIRE(twelve.exit_code == 0);
  CHECK(twelve.out.find("\nrollout 11: start (") != std::string::npos);
  CHECK(twelve.out.find("\nrollout 12:") == std::string::npos);
  // The default of 3 asks for no more roll-outs than there are demonstrations.
  const Outcome two = Run(dir, "quickstart --demos 2 --out q2");
  REQUIRE(two.exit_code == 0);
  CHECK(two.out.find("\nrollout 1: start (") != std::string::npos);
  CHECK(two.out.find("\nrollout 2:") == std::string::npos);
}

}  // namespace
}  // namespace boptgmm
