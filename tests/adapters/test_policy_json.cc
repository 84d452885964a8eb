// Policy JSON store: bit-exact round trip, numpy-friendly layout, one precise
// message per malformed file, and atomic replacement.

#include <signal.h>
#include <sys/resource.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <string>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "adapters/temp_dir.h"
#include "application/fakes.h"
#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/adapters/files/policy_json.h"

namespace boptgmm {
namespace {

using testing::MakeDocument;
using testing::MakeLinearGmm;
using testing::MessageContains;
using testing::SameDocument;
using testing::TempDir;
using testing::WriteText;

// A mixture whose cross blocks were "optimised" so the joint covariance is
// indefinite while Σ_s stays positive definite: loadable for regression only.
Gmm MakeCrossBlockGmm() {
  const Gmm base = MakeLinearGmm(3, {-1.0, -0.5, -2.0});
  std::vector<Eigen::MatrixXd> covariances = base.covariances();
  Eigen::MatrixXd& c = covariances[1];
  c.bottomLeftCorner(3, 3) *= 40.0;
  c.topRightCorner(3, 3) = c.bottomLeftCorner(3, 3).transpose();
  return Gmm(base.weights(), base.means(), covariances, 3, CovarianceRequirement::kRegression);
}

TEST_CASE("policy JSON round trip is bit-exact, also for indefinite joint covariances",
          "[adapters][files][policy_json]") {
  TempDir dir;
  const bool cross_block = GENERATE(false, true);
  const PolicyDocument document =
      MakeDocument(cross_block ? MakeCrossBlockGmm() : MakeLinearGmm(3, {-1.0, 0.3, -2.0}));
  REQUIRE(document.gmm.joint_positive_definite() == !cross_block);
  const auto store = MakeJsonPolicyStore({.path = dir / "policy.json"});
  store->Save(document);
  const PolicyDocument loaded = store->Load();
  CHECK(SameDocument(loaded, document));
  CHECK(loaded.gmm.joint_positive_definite() == !cross_block);
  CHECK(store->Describe() == (dir / "policy.json").string());
}

TEST_CASE("policy JSON has the documented layout", "[adapters][files][policy_json]") {
  TempDir dir;
  const PolicyDocument document = MakeDocument(MakeLinearGmm(3, {-1.0, -0.5, -2.0}));
  MakeJsonPolicyStore({.path = dir / "policy.json"})->Save(document);
  const nlohmann::json j = nlohmann::json::parse(testing::ReadText(dir / "policy.json"));
  CHECK(j["format"] == "bopt-gmm-policy");
  CHECK(j["version"] == 1);
  CHECK(j["state_dim"] == 3);
  REQUIRE(j["weights"].size() == 3);
  REQUIRE(j["means"].size() == 3);
  REQUIRE(j["means"][2].size() == 6);
  REQUIRE(j["covariances"].size() == 3);
  REQUIRE(j["covariances"][2].size() == 6);
  REQUIRE(j["covariances"][2][1].size() == 6);
  // [s, ṡ] order, row-major nesting: covariances[k][i][j] = Σ_k(i, j).
  CHECK(j["covariances"][2][4][1].get<double>() == document.gmm.covariances()[2](4, 1));
  CHECK(j["means"][1][5].get<double>() == document.gmm.means()[1](5));
  CHECK(j["fit"]["iterations"] == 12);
  CHECK(j["fit"]["converged"] == true);
  CHECK(j["fit"]["bic"].get<double>() == document.fit.summary.bic);
  CHECK(j["fit"]["options"]["reg_covar"].get<double>() == 1e-7);
  CHECK(j["fit"]["training_rows"]["velocity_estimate"] == "central_difference");
  CHECK(j["provenance"]["seed"].get<std::uint64_t>() == 18446744073709551615ull);
  CHECK(j["provenance"]["demo_file"] == document.provenance.demo_file);
  // Humans read it too: one matrix row per line.
  const std::string text = testing::ReadText(dir / "policy.json");
  CHECK(std::count(text.begin(), text.end(), '\n') < 80);
}

// Writes a valid document, applies `edit` to its JSON and returns the load error.
std::string LoadErrorAfter(const TempDir& dir, const std::function<void(nlohmann::json&)>& edit) {
  const std::filesystem::path path = dir / "policy.json";
  MakeJsonPolicyStore({.path = path})->Save(MakeDocument(MakeLinearGmm(3, {-1.0, -0.5, -2.0})));
  nlohmann::json j = nlohmann::json::parse(testing::ReadText(path));
  edit(j);
  WriteText(path, j.dump(2));
  try {
    MakeJsonPolicyStore({.path = path})->Load();
  } catch (const FileFormatError& e) {
    const std::string prefix = path.string() + ": ";
    REQUIRE(std::string(e.what()).rfind(prefix, 0) == 0);
    CHECK(e.path() == path);
    return std::string(e.what()).substr(prefix.size());
  }
  FAIL("no FileFormatError");
  return "";
}

TEST_CASE("policy JSON loading names the JSON path of every problem",
          "[adapters][files][policy_json]") {
  TempDir dir;
  using J = nlohmann::json;
  const struct {
    const char* what;
    std::function<void(J&)> edit;
    std::string message;  // a prefix of the detail after "<path>: "
  } cases[] = {
      {"top level", [](J& j) { j = J::array({1, 2}); },
       "expected a JSON object at the top level, got an array"},
      {"no format", [](J& j) { j.erase("format"); },
       "missing key 'format' (is this a bopt-gmm policy file?)"},
      {"other format", [](J& j) { j["format"] = "gmr-model"; },
       "format: expected \"bopt-gmm-policy\", got \"gmr-model\""},
      {"format not a string", [](J& j) { j["format"] = 3; },
       "format: expected a string, got an integer (3)"},
      {"newer version", [](J& j) { j["version"] = 2; },
       "version: unsupported version 2; this build of bopt-gmm reads version 1"},
      {"version missing", [](J& j) { j.erase("version"); }, "missing key 'version'"},
      {"state_dim 0", [](J& j) { j["state_dim"] = 0; },
       "state_dim: integer 0 is out of range [1, 2147483647]"},
      {"state_dim float", [](J& j) { j["state_dim"] = 3.0; },
       "state_dim: expected an integer, got a number (3.0)"},
      {"state_dim disagrees", [](J& j) { j["state_dim"] = 2; },
       "means[0]: expected 4 entries (2 x state_dim = 4), got 6"},
      {"weights missing", [](J& j) { j.erase("weights"); }, "missing key 'weights'"},
      {"weights object", [](J& j) { j["weights"] = J::object(); },
       "weights: expected an array, got an object"},
      {"weights empty", [](J& j) { j["weights"] = J::array(); },
       "weights: expected at least one component, got an empty array"},
      {"weight a string", [](J& j) { j["weights"][1] = "0.3"; },
       "weights[1]: expected a number, got a string (\"0.3\")"},
      {"weight a boolean", [](J& j) { j["weights"][0] = true; },
       "weights[0]: expected a number, got a boolean (true)"},
      {"too few means", [](J& j) { j["means"].erase(2); },
       "means: expected 3 entries (one per weight), got 2"},
      {"short mean", [](J& j) { j["means"][1].erase(5); },
       "means[1]: expected 6 entries (2 x state_dim = 6), got 5"},
      {"covariance entry a string", [](J& j) { j["covariances"][2][1][4] = "x"; },
       "covariances[2][1][4]: expected a number, got a string (\"x\")"},
      {"covariance entry null (NaN)", [](J& j) { j["covariances"][2][1][4] = nullptr; },
       "covariances[2][1][4]: expected a number, got null (a NaN or infinity cannot be stored)"},
      {"covariance row short", [](J& j) { j["covariances"][1][3].erase(0); },
       "covariances[1][3]: expected 6 entries (2 x state_dim = 6 columns), got 5"},
      {"covariance rows missing", [](J& j) { j["covariances"][0].erase(5); },
       "covariances[0]: expected 6 entries (2 x state_dim = 6 rows), got 5"},
      {"too many covariances", [](J& j) { j["covariances"].push_back(j["covariances"][0]); },
       "covariances: expected 3 entries (one per weight), got 4"},
      {"fit missing", [](J& j) { j.erase("fit"); }, "missing key 'fit'"},
      {"fit bic missing", [](J& j) { j["fit"].erase("bic"); }, "fit: missing key 'bic'"},
      {"fit converged a number", [](J& j) { j["fit"]["converged"] = 1; },
       "fit.converged: expected true or false, got an integer (1)"},
      {"fit tol a string", [](J& j) { j["fit"]["options"]["tol"] = "small"; },
       "fit.options.tol: expected a number, got a string (\"small\")"},
      {"fit trace entry", [](J& j) { j["fit"]["log_likelihood_trace"][2] = nullptr; },
       "fit.log_likelihood_trace[2]: expected a number, got null"},
      {"fit velocity estimate", [](J& j) { j["fit"]["training_rows"]["velocity_estimate"] = "x"; },
       "fit.training_rows.velocity_estimate: expected \"backward_difference\" or "
       "\"central_difference\", got \"x\""},
      {"provenance seed negative", [](J& j) { j["provenance"]["seed"] = -1; },
       "provenance.seed: expected a non-negative integer, got an integer (-1)"},
      {"provenance command missing", [](J& j) { j["provenance"].erase("command"); },
       "provenance: missing key 'command'"},
      {"weights do not sum to 1", [](J& j) { j["weights"][0] = 0.5; },
       "not a valid mixture: Gmm: weights sum to"},
      {"state block not positive definite", [](J& j) { j["covariances"][1][0][0] = -1.0; },
       "not a valid mixture: Gmm: component 1 state covariance block is not positive definite"},
  };
  for (const auto& c : cases) {
    INFO(c.what);
    const std::string detail = LoadErrorAfter(dir, c.edit);
    CHECK(detail.substr(0, c.message.size()) == c.message);
  }
}

TEST_CASE("policy JSON syntax errors give line and column", "[adapters][files][policy_json]") {
  TempDir dir;
  const std::filesystem::path path = dir / "policy.json";
  const struct {
    const char* text;
    const char* message;  // a prefix of the detail
  } cases[] = {
      {"{\n  \"format\": tru\n}\n", "line 2, column 16: JSON syntax error: syntax error"},
      {"{\"format\": 1,", "line 1, column 14: JSON syntax error: syntax error"},
      {"", "line 1, column 1: JSON syntax error: syntax error"},
      {"{\n\n  \"weights\": [NaN]\n}", "line 3, column 15: JSON syntax error: syntax error"},
      {"{\n \"weights\": [1e400]\n}", "line 2, column 14: number 1e400 is out of range"},
  };
  for (const auto& c : cases) {
    INFO(c.text);
    WriteText(path, c.text);
    try {
      MakeJsonPolicyStore({.path = path})->Load();
      FAIL("no error");
    } catch (const FileFormatError& e) {
      const std::string detail = std::string(e.what()).substr(path.string().size() + 2);
      CHECK(detail.substr(0, std::strlen(c.message)) == c.message);
    }
  }
  CHECK_THROWS_MATCHES(MakeJsonPolicyStore({.path = dir / "absent.json"})->Load(),
                       FileAccessError, MessageContains("No such file or directory"));
}

TEST_CASE("policy JSON refuses a control byte anywhere, NUL included, with its byte offset",
          "[adapters][files][policy_json]") {
  TempDir dir;
  const std::filesystem::path path = dir / "policy.json";
  const auto store = MakeJsonPolicyStore({.path = path});
  store->Save(MakeDocument(MakeLinearGmm(1, {-1.0})));
  const std::string valid = testing::ReadText(path);
  const std::string offset = std::to_string(valid.size());
  const std::string last_line = std::to_string(std::count(valid.begin(), valid.end(), '\n') + 1);
  // A NUL after a complete document: nlohmann's lexer stops there, so before
  // the byte check the garbage behind it was ignored and the file loaded.
  WriteText(path, valid + std::string(1, '\0') + "garbage");
  CHECK_THROWS_MATCHES(store->Load(), FileFormatError,
                       Catch::Matchers::Message(path.string() + ": byte offset " + offset +
                                                " (line " + last_line +
                                                ", column 1): control byte 0x00 (NUL) cannot "
                                                "appear in a text file; the file is damaged"));
  // A NUL in the middle, and another control byte inside a string.
  std::string damaged = valid;
  const std::size_t at = damaged.find("\"weights\"");
  REQUIRE(at != std::string::npos);
  damaged[at + 2] = '\0';
  WriteText(path, damaged);
  CHECK_THROWS_MATCHES(store->Load(), FileFormatError,
                       MessageContains(": byte offset " + std::to_string(at + 2) + " (line "));
  damaged[at + 2] = '\x07';
  WriteText(path, damaged);
  CHECK_THROWS_MATCHES(store->Load(), FileFormatError, MessageContains("control byte 0x07 cannot"));
  // Tabs, CR and LF are text; the intact file still loads.
  WriteText(path, "\t\r\n" + valid);
  CHECK(SameDocument(store->Load(), MakeDocument(MakeLinearGmm(1, {-1.0}))));
}

TEST_CASE("policy JSON save is atomic: a failed write leaves the old file intact",
          "[adapters][files][policy_json][atomic]") {
  TempDir dir;
  const std::filesystem::path path = dir / "policy.json";
  const auto store = MakeJsonPolicyStore({.path = path});
  store->Save(MakeDocument(MakeLinearGmm(1, {-1.0})));
  const std::string old_text = testing::ReadText(path);
  const PolicyDocument bigger = MakeDocument(MakeLinearGmm(3, {-1.0, -0.5, -2.0}));

  SECTION("the disk fills up mid-write (file size limit)") {
    // RLIMIT_FSIZE binds root too: writes past it fail with EFBIG.
    rlimit original{};
    REQUIRE(::getrlimit(RLIMIT_FSIZE, &original) == 0);
    const auto previous_handler = ::signal(SIGXFSZ, SIG_IGN);
    rlimit limited = original;
    limited.rlim_cur = 512;
    REQUIRE(::setrlimit(RLIMIT_FSIZE, &limited) == 0);
    bool threw = false;
    std::string message;
    try {
      store->Save(bigger);
    } catch (const FileAccessError& e) {
      threw = true;
      message = e.what();
    }
    ::setrlimit(RLIMIT_FSIZE, &original);
    ::signal(SIGXFSZ, previous_handler);
    CHECK(threw);
    CHECK(message == path.string() + ": cannot write: File too large");
  }
  SECTION("a directory is in the way (refused before any temporary is made)") {
    const std::filesystem::path blocked = dir / "blocked.json";
    std::filesystem::create_directory(blocked);
    WriteText(blocked / "keep", "k");
    CHECK_THROWS_MATCHES(MakeJsonPolicyStore({.path = blocked})->Save(bigger), FileAccessError,
                         Catch::Matchers::Message(blocked.string() +
                                                  ": cannot write: Is a directory"));
    CHECK(testing::ReadText(blocked / "keep") == "k");
  }
  SECTION("the document cannot be represented") {
    PolicyDocument bad = bigger;
    bad.fit.summary.bic = std::numeric_limits<double>::infinity();
    CHECK_THROWS_MATCHES(store->Save(bad), InvalidArgument, MessageContains("fit.bic is not finite"));
  }
  SECTION("the parent is a file") {
    WriteText(dir / "plain", "");
    const std::filesystem::path impossible = dir / "plain" / "policy.json";
    CHECK_THROWS_MATCHES(MakeJsonPolicyStore({.path = impossible})->Save(bigger), FileAccessError,
                         Catch::Matchers::Message(
                             impossible.string() + ": cannot write: creating a temporary file in '" +
                             (dir / "plain").string() + "' failed: Not a directory"));
  }
  // Whatever failed, the old policy is untouched and no temporary file is left.
  CHECK(testing::ReadText(path) == old_text);
  CHECK(SameDocument(store->Load(), MakeDocument(MakeLinearGmm(1, {-1.0}))));
  for (const std::string& name : dir.Entries()) {
    CHECK(name.find(".tmp.") == std::string::npos);
  }
}

TEST_CASE("policy JSON save replaces the previous document", "[adapters][files][policy_json]") {
  TempDir dir;
  const auto store = MakeJsonPolicyStore({.path = dir / "policy.json"});
  store->Save(MakeDocument(MakeLinearGmm(1, {-1.0})));
  const PolicyDocument second = MakeDocument(MakeLinearGmm(2, {-3.0, -1.0, -0.5}));
  store->Save(second);
  CHECK(SameDocument(store->Load(), second));
  CHECK(dir.Entries() == std::vector<std::string>{"policy.json"});
}

}  // namespace
}  // namespace boptgmm
