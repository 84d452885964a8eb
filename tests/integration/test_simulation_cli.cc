// Runs the real bopt-gmm binary on the simulated tasks: demos -> fit ->
// evaluate, thread-count independence of evaluate's JSON, and one-line errors
// with the documented exit codes. Episode counts are small to keep it fast.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <set>
#include <sstream>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "adapters/temp_dir.h"
#include "integration/run_cli.h"

namespace boptgmm {
namespace {

using testing::ReadText;
using testing::TempDir;

using testing::CheckFails;
using testing::CountLines;
using Outcome = testing::CliOutcome;

Outcome Run(const TempDir& dir, const std::string& args) { return testing::RunCli(dir, args); }

// The distinct values of the first CSV column below the header.
std::set<std::string> FirstColumnValues(const std::string& csv, int* rows) {
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  std::set<std::string> values;
  *rows = 0;
  while (std::getline(in, line)) {
    values.insert(line.substr(0, line.find(',')));
    ++*rows;
  }
  return values;
}

}  // namespace

TEST_CASE("demos -> fit -> evaluate on the hatch, identical on 1 and 2 threads",
          "[integration][simulation]") {
  TempDir dir;
  const Outcome demos = Run(dir, "demos --task hatch --count 4 --seed 2 --out demos.csv");
  INFO("demos stderr: " << demos.err);
  REQUIRE(demos.exit_code == 0);
  const std::string csv = ReadText(dir / "demos.csv");
  CHECK(csv.rfind("demo,t,x,y,z,vx,vy,vz,", 0) == 0);
  int demo_rows = 0;
  CHECK(FirstColumnValues(csv, &demo_rows) == std::set<std::string>{"0", "1", "2", "3"});
  CHECK(demo_rows > 4 * 60);  // every hatch demonstration takes more than 2 s

  // The same seed records the same file.
  REQUIRE(Run(dir, "demos --task hatch --count 4 --seed 2 --out again.csv").exit_code == 0);
  CHECK(ReadText(dir / "again.csv") == csv);

  const Outcome fit = Run(dir, "fit --demos demos.csv --components 3 --out policy.json");
  INFO("fit stderr: " << fit.err);
  REQUIRE(fit.exit_code == 0);

  const std::string evaluate =
      "evaluate --task hatch --policy policy.json --episodes 6 --seed 5 --format json";
  const Outcome one = Run(dir, evaluate + " --threads 1 --trajectories one.csv");
  const Outcome two = Run(dir, evaluate + " --threads 2 --trajectories two.csv");
  INFO("evaluate stderr: " << one.err << two.err);
  REQUIRE(one.exit_code == 0);
  REQUIRE(two.exit_code == 0);
  CHECK(one.out == two.out);
  CHECK(ReadText(dir / "one.csv") == ReadText(dir / "two.csv"));

  const nlohmann::json result = nlohmann::json::parse(one.out);
  CHECK(result.at("episodes") == 6);
  const int successes = result.at("successes");
  CHECK(successes >= 0);
  CHECK(successes <= 6);
  const double rate = result.at("success_rate");
  CHECK(rate == Approx(successes / 6.0));
  CHECK(result.at("ci_low").get<double>() <= rate);
  CHECK(result.at("ci_high").get<double>() >= rate);
  const double mean_steps = result.at("mean_steps");
  CHECK(mean_steps > 0.0);
  CHECK(mean_steps <= 600.0);
  int reason_total = 0;
  for (const auto& [name, count] : result.at("reasons").items()) {
    CHECK(std::set<std::string>{"success", "horizon", "left_workspace", "simulation_error"}.count(
              name) == 1);
    reason_total += count.get<int>();
  }
  CHECK(reason_total == 6);
  CHECK(result.at("reasons").value("success", 0) == successes);

  // One trajectory row per observation: steps + 1 per episode.
  int trajectory_rows = 0;
  CHECK(FirstColumnValues(ReadText(dir / "one.csv"), &trajectory_rows).size() == 6);
  CHECK(trajectory_rows == static_cast<int>(std::lround(6 * mean_steps)) + 6);

  // The text format reports the same numbers.
  const Outcome text = Run(dir, "evaluate --task hatch --policy policy.json --episodes 6 --seed 5");
  REQUIRE(text.exit_code == 0);
  CHECK(text.out.rfind("hatch: " + std::to_string(successes) + "/6 episodes succeeded", 0) == 0);
}

TEST_CASE("Simulation commands fail with one line and the documented exit code",
          "[integration][simulation]") {
  TempDir dir;
  REQUIRE(Run(dir, "demos --task drawer --count 2 --seed 1 --out demos.csv").exit_code == 0);
  REQUIRE(Run(dir, "fit --demos demos.csv --components 2 --out policy.json").exit_code == 0);

  // Usage errors: exit code 2.
  CheckFails(Run(dir, "evaluate --task window --policy policy.json"), 2, "evaluate",
             "unknown task 'window' (known: hatch, drawer, door)");
  CheckFails(Run(dir, "demos --task window --out x.csv"), 2, "demos", "unknown task 'window'");
  CheckFails(Run(dir, "evaluate --task drawer --policy policy.json --episodes 0"), 2, "evaluate",
             "--episodes must be >= 1");
  CheckFails(Run(dir, "demos --task drawer --count 0 --out x.csv"), 2, "demos",
             "--count must be in [1, 1000], got 0");
  CheckFails(Run(dir, "evaluate --task drawer --policy policy.json --format xml"), 2, "evaluate",
             "--format");
  CheckFails(Run(dir, "evaluate --task drawer"), 2, "evaluate", "--policy");

  // Missing files: exit code 1, naming the file.
  CheckFails(Run(dir, "evaluate --task drawer --policy missing.json"), 1, "evaluate",
             "missing.json");
  CheckFails(Run(dir, "evaluate --task drawer --policy policy.json --model /nonexistent/m.xml"), 1,
             "evaluate", "/nonexistent/m.xml");
  CHECK(dir.Entries() == std::vector<std::string>{"demos.csv", "policy.json"});
}

}  // namespace boptgmm
