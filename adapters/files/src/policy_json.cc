#include "boptgmm/adapters/files/policy_json.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <utility>

#include <nlohmann/json.hpp>

#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/domain/errors.h"
#include "text_file.h"

namespace boptgmm {
namespace {

// Insertion-ordered so the file reads top-down: format, shapes, model, fit, provenance.
using Json = nlohmann::ordered_json;

constexpr const char* kFormat = "bopt-gmm-policy";
constexpr int kVersion = 1;
constexpr int kMaxStateDim = 10000;  // a sanity bound; real policies have |S| <= 10

// ---------------------------------------------------------------------------
// Writing

const char* ToString(VelocityEstimate estimate) {
  switch (estimate) {
    case VelocityEstimate::kBackwardDifference: return "backward_difference";
    case VelocityEstimate::kCentralDifference: return "central_difference";
  }
  return "backward_difference";
}

double Finite(double value, const char* what) {
  if (!std::isfinite(value)) {
    throw InvalidArgument(std::string("policy JSON: fit.") + what + " is not finite (" +
                          std::to_string(value) + "); JSON cannot hold it");
  }
  return value;
}

Json VectorToJson(const Eigen::VectorXd& v) {
  Json array = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) array.push_back(v(i));
  return array;
}

Json MatrixToJson(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

Json ToJson(const PolicyDocument& document) {
  const Gmm& gmm = document.gmm;
  const FitRecord& fit = document.fit;
  const EmSummary& summary = fit.summary;
  Json j;
  j["format"] = kFormat;
  j["version"] = kVersion;
  j["state_dim"] = gmm.state_dim();
  j["weights"] = VectorToJson(gmm.weights());
  j["means"] = Json::array();
  j["covariances"] = Json::array();
  for (int k = 0; k < gmm.num_components(); ++k) {
    j["means"].push_back(VectorToJson(gmm.means()[k]));
    j["covariances"].push_back(MatrixToJson(gmm.covariances()[k]));
  }

  Json trace = Json::array();
  for (double value : summary.log_likelihood_trace) trace.push_back(Finite(value, "trace"));
  j["fit"] = {
      {"iterations", summary.iterations},
      {"converged", summary.converged},
      {"mean_log_likelihood", Finite(summary.mean_log_likelihood, "mean_log_likelihood")},
      {"bic", Finite(summary.bic, "bic")},
      {"aic", Finite(summary.aic, "aic")},
      {"best_init", summary.best_init},
      {"num_demonstrations", fit.num_demonstrations},
      {"num_samples", fit.num_samples},
      {"options",
       {{"num_components", fit.options.num_components},
        {"max_iter", fit.options.max_iter},
        {"tol", Finite(fit.options.tol, "options.tol")},
        {"reg_covar", Finite(fit.options.reg_covar, "options.reg_covar")},
        {"n_init", fit.options.n_init}}},
      {"training_rows", {{"velocity_estimate", ToString(fit.training_rows.velocity_estimate)}}},
      {"log_likelihood_trace", std::move(trace)},
  };
  const Provenance& provenance = document.provenance;
  j["provenance"] = {
      {"software_version", provenance.software_version},
      {"created_utc", provenance.created_utc},
      {"demo_file", provenance.demo_file},
      {"seed", provenance.seed},
      {"command", provenance.command},
  };
  return j;
}

std::string Dump(const Json& j) {
  // Replace invalid UTF-8 (e.g. in a command line) instead of failing the save.
  return j.dump(-1, ' ', false, Json::error_handler_t::replace);
}

// Pretty-prints with one number array per line, so a 6x6 covariance reads as
// six rows instead of 36 lines. nlohmann's number output is the shortest form
// that parses back to the same double.
void Emit(const Json& j, int indent, std::string* out) {
  const auto nested = [](const Json& array) {
    return std::any_of(array.begin(), array.end(),
                       [](const Json& e) { return e.is_array() || e.is_object(); });
  };
  const std::string inner(static_cast<std::size_t>(indent + 2), ' ');
  if (j.is_object() && !j.empty()) {
    *out += "{\n";
    bool first = true;
    for (const auto& item : j.items()) {
      *out += first ? "" : ",\n";
      first = false;
      *out += inner + Dump(Json(item.key())) + ": ";
      Emit(item.value(), indent + 2, out);
    }
    *out += "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "}";
  } else if (j.is_array() && nested(j)) {
    *out += "[\n";
    for (std::size_t i = 0; i < j.size(); ++i) {
      *out += (i ? ",\n" : "") + inner;
      Emit(j[i], indent + 2, out);
    }
    *out += "\n" + std::string(static_cast<std::size_t>(indent), ' ') + "]";
  } else {
    *out += Dump(j);
  }
}

// ---------------------------------------------------------------------------
// Reading: every accessor names the JSON path of what it rejects.

std::string Child(const std::string& parent, const std::string& key) {
  return parent.empty() ? key : parent + "." + key;
}
std::string Index(const std::string& parent, std::size_t i) {
  return parent + "[" + std::to_string(i) + "]";
}

std::string Describe(const Json& j) {
  if (j.is_null()) return "null (a NaN or infinity cannot be stored)";
  if (j.is_string()) return "a string (" + Dump(j) + ")";
  if (j.is_boolean()) return std::string("a boolean (") + (j.get<bool>() ? "true" : "false") + ")";
  if (j.is_array()) return "an array";
  if (j.is_object()) return "an object";
  if (j.is_number_float()) return "a number (" + Dump(j) + ")";
  return "an integer (" + Dump(j) + ")";
}

class PolicyReader {
 public:
  explicit PolicyReader(const std::filesystem::path& path) : path_(path) {}

  [[noreturn]] void Fail(const std::string& json_path, const std::string& detail) const {
    throw FileFormatError(path_, json_path.empty() ? detail : json_path + ": " + detail);
  }

  void RequireObject(const Json& j, const std::string& p) const {
    if (!j.is_object()) Fail(p, "expected an object, got " + Describe(j));
  }

  const Json& Key(const Json& object, const std::string& p, const std::string& key) const {
    const auto it = object.find(key);
    if (it == object.end()) Fail(p, "missing key '" + key + "'");
    return *it;
  }

  const Json* OptionalKey(const Json& object, const std::string& key) const {
    const auto it = object.find(key);
    return it == object.end() ? nullptr : &*it;
  }

  double Number(const Json& j, const std::string& p) const {
    if (!j.is_number()) Fail(p, "expected a number, got " + Describe(j));
    const double value = j.get<double>();
    if (!std::isfinite(value)) Fail(p, "number is not finite");
    return value;
  }

  long long Integer(const Json& j, const std::string& p, long long min, long long max) const {
    if (!j.is_number_integer()) Fail(p, "expected an integer, got " + Describe(j));
    if (j.is_number_unsigned() && j.get<std::uint64_t>() > static_cast<std::uint64_t>(max)) {
      Fail(p, "integer " + Dump(j) + " is out of range [" + std::to_string(min) + ", " +
                  std::to_string(max) + "]");
    }
    const long long value = j.get<long long>();
    if (value < min || value > max) {
      Fail(p, "integer " + std::to_string(value) + " is out of range [" + std::to_string(min) +
                  ", " + std::to_string(max) + "]");
    }
    return value;
  }

  int Int(const Json& j, const std::string& p, int min = std::numeric_limits<int>::min()) const {
    return static_cast<int>(Integer(j, p, min, std::numeric_limits<int>::max()));
  }

  std::uint64_t Unsigned(const Json& j, const std::string& p) const {
    if (!j.is_number_unsigned()) {
      Fail(p, "expected a non-negative integer, got " + Describe(j));
    }
    return j.get<std::uint64_t>();
  }

  bool Bool(const Json& j, const std::string& p) const {
    if (!j.is_boolean()) Fail(p, "expected true or false, got " + Describe(j));
    return j.get<bool>();
  }

  std::string String(const Json& j, const std::string& p) const {
    if (!j.is_string()) Fail(p, "expected a string, got " + Describe(j));
    return j.get<std::string>();
  }

  // An array of exactly `size` entries (any size when nullopt).
  const Json& Array(const Json& j, const std::string& p, std::optional<std::size_t> size,
                    const std::string& why) const {
    if (!j.is_array()) Fail(p, "expected an array, got " + Describe(j));
    if (size && j.size() != *size) {
      Fail(p, "expected " + std::to_string(*size) + " entries (" + why + "), got " +
                  std::to_string(j.size()));
    }
    return j;
  }

  Eigen::VectorXd Vector(const Json& j, const std::string& p, std::size_t size,
                         const std::string& why) const {
    Array(j, p, size, why);
    Eigen::VectorXd v(static_cast<Eigen::Index>(size));
    for (std::size_t i = 0; i < size; ++i) v(static_cast<Eigen::Index>(i)) = Number(j[i], Index(p, i));
    return v;
  }

  PolicyDocument Read(const Json& root) const {
    if (!root.is_object()) Fail("", "expected a JSON object at the top level, got " + Describe(root));

    // Identify the file before judging its content.
    if (!root.contains("format")) Fail("", "missing key 'format' (is this a bopt-gmm policy file?)");
    const std::string format = String(root["format"], "format");
    if (format != kFormat) {
      Fail("format", "expected \"" + std::string(kFormat) + "\", got " + Dump(root["format"]));
    }
    const long long version =
        Integer(Key(root, "", "version"), "version", std::numeric_limits<long long>::min(),
                std::numeric_limits<long long>::max());
    if (version != kVersion) {
      Fail("version", "unsupported version " + std::to_string(version) +
                          "; this build of bopt-gmm reads version " + std::to_string(kVersion));
    }

    // The mixture; K comes from the weights, d = 2·state_dim.
    const int state_dim = Int(Key(root, "", "state_dim"), "state_dim", 1);
    if (state_dim > kMaxStateDim) {
      Fail("state_dim", "state_dim " + std::to_string(state_dim) + " exceeds " +
                            std::to_string(kMaxStateDim));
    }
    const std::size_t d = 2 * static_cast<std::size_t>(state_dim);
    const std::string joint = "2 x state_dim = " + std::to_string(d);
    const Json& weights_json = Array(Key(root, "", "weights"), "weights", std::nullopt, "");
    const std::size_t k_count = weights_json.size();
    if (k_count == 0) Fail("weights", "expected at least one component, got an empty array");
    Eigen::VectorXd weights = Vector(weights_json, "weights", k_count, "");
    const std::string per_component = "one per weight";
    const Json& means_json = Array(Key(root, "", "means"), "means", k_count, per_component);
    const Json& covariances_json =
        Array(Key(root, "", "covariances"), "covariances", k_count, per_component);
    std::vector<Eigen::VectorXd> means;
    std::vector<Eigen::MatrixXd> covariances;
    for (std::size_t k = 0; k < k_count; ++k) {
      means.push_back(Vector(means_json[k], Index("means", k), d, joint));
      const std::string pk = Index("covariances", k);
      const Json& rows = Array(covariances_json[k], pk, d, joint + " rows");
      Eigen::MatrixXd sigma(static_cast<Eigen::Index>(d), static_cast<Eigen::Index>(d));
      for (std::size_t r = 0; r < d; ++r) {
        sigma.row(static_cast<Eigen::Index>(r)) =
            Vector(rows[r], Index(pk, r), d, joint + " columns").transpose();
      }
      covariances.push_back(std::move(sigma));
    }

    FitRecord fit = ReadFit(Key(root, "", "fit"));
    Provenance provenance = ReadProvenance(Key(root, "", "provenance"));

    try {
      Gmm gmm(std::move(weights), std::move(means), std::move(covariances), state_dim,
              CovarianceRequirement::kRegression);
      return PolicyDocument{std::move(gmm), std::move(fit), std::move(provenance)};
    } catch (const InvalidArgument& e) {
      Fail("", std::string("not a valid mixture: ") + e.what());
    }
  }

  FitRecord ReadFit(const Json& j) const {
    const std::string p = "fit";
    RequireObject(j, p);
    FitRecord fit;
    EmSummary& summary = fit.summary;
    summary.iterations = Int(Key(j, p, "iterations"), Child(p, "iterations"), 0);
    summary.converged = Bool(Key(j, p, "converged"), Child(p, "converged"));
    summary.mean_log_likelihood =
        Number(Key(j, p, "mean_log_likelihood"), Child(p, "mean_log_likelihood"));
    summary.bic = Number(Key(j, p, "bic"), Child(p, "bic"));
    summary.aic = Number(Key(j, p, "aic"), Child(p, "aic"));
    if (const Json* v = OptionalKey(j, "best_init")) {
      summary.best_init = Int(*v, Child(p, "best_init"), 0);
    }
    if (const Json* v = OptionalKey(j, "num_demonstrations")) {
      fit.num_demonstrations = Int(*v, Child(p, "num_demonstrations"), 0);
    }
    if (const Json* v = OptionalKey(j, "num_samples")) {
      fit.num_samples = Int(*v, Child(p, "num_samples"), 0);
    }
    if (const Json* v = OptionalKey(j, "log_likelihood_trace")) {
      const std::string pt = Child(p, "log_likelihood_trace");
      Array(*v, pt, std::nullopt, "");
      for (std::size_t i = 0; i < v->size(); ++i) {
        summary.log_likelihood_trace.push_back(Number((*v)[i], Index(pt, i)));
      }
    }

    const std::string po = Child(p, "options");
    const Json& options = Key(j, p, "options");
    RequireObject(options, po);
    fit.options.num_components = Int(Key(options, po, "num_components"), Child(po, "num_components"));
    fit.options.max_iter = Int(Key(options, po, "max_iter"), Child(po, "max_iter"));
    fit.options.tol = Number(Key(options, po, "tol"), Child(po, "tol"));
    fit.options.reg_covar = Number(Key(options, po, "reg_covar"), Child(po, "reg_covar"));
    fit.options.n_init = Int(Key(options, po, "n_init"), Child(po, "n_init"));

    if (const Json* rows = OptionalKey(j, "training_rows")) {
      const std::string pr = Child(p, "training_rows");
      RequireObject(*rows, pr);
      const std::string pe = Child(pr, "velocity_estimate");
      const std::string estimate = String(Key(*rows, pr, "velocity_estimate"), pe);
      if (estimate == "backward_difference") {
        fit.training_rows.velocity_estimate = VelocityEstimate::kBackwardDifference;
      } else if (estimate == "central_difference") {
        fit.training_rows.velocity_estimate = VelocityEstimate::kCentralDifference;
      } else {
        Fail(pe, "expected \"backward_difference\" or \"central_difference\", got \"" +
                     estimate + "\"");
      }
    }
    return fit;
  }

  Provenance ReadProvenance(const Json& j) const {
    const std::string p = "provenance";
    RequireObject(j, p);
    Provenance provenance;
    provenance.software_version =
        String(Key(j, p, "software_version"), Child(p, "software_version"));
    provenance.created_utc = String(Key(j, p, "created_utc"), Child(p, "created_utc"));
    provenance.demo_file = String(Key(j, p, "demo_file"), Child(p, "demo_file"));
    provenance.seed = Unsigned(Key(j, p, "seed"), Child(p, "seed"));
    provenance.command = String(Key(j, p, "command"), Child(p, "command"));
    return provenance;
  }

 private:
  const std::filesystem::path& path_;
};

// nlohmann's messages start "[json.exception.parse_error.101] parse error at
// line 1, column 5: "; keep only the explanation after that.
std::string Explanation(const std::string& what) {
  const std::size_t syntax = what.find("syntax error");
  if (syntax != std::string::npos) return what.substr(syntax);
  const std::size_t bracket = what.find("] ");
  return bracket == std::string::npos ? what : what.substr(bracket + 2);
}

Json Parse(const std::string& text, const std::filesystem::path& path) {
  // nlohmann's lexer takes a NUL byte for the end of the input and would
  // ignore whatever follows it; refuse such bytes first.
  files_internal::RequireTextBytes(text, path);
  try {
    return Json::parse(text);
  } catch (const Json::parse_error& e) {
    // e.byte is the 1-based index of the last character read.
    const std::size_t offset = e.byte == 0 ? 0 : e.byte - 1;
    throw FileFormatError(path, files_internal::LineAndColumn(text, offset) +
                                    ": JSON syntax error: " + Explanation(e.what()));
  } catch (const Json::out_of_range& e) {
    // A number too large for a double (1e400) carries no offset; find the
    // token the message quotes.
    const std::string what = e.what();
    const std::size_t open = what.find('\'');
    const std::size_t close = what.rfind('\'');
    if (open != std::string::npos && close > open) {
      const std::string token = what.substr(open + 1, close - open - 1);
      const std::size_t at = text.find(token);
      if (at != std::string::npos) {
        throw FileFormatError(path, files_internal::LineAndColumn(text, at) + ": number " + token +
                                        " is out of range (not finite)");
      }
    }
    throw FileFormatError(path, "JSON error: " + Explanation(what));
  } catch (const Json::exception& e) {
    throw FileFormatError(path, "JSON error: " + Explanation(e.what()));
  }
}

class JsonPolicyStore final : public PolicyStore {
 public:
  explicit JsonPolicyStore(JsonPolicyStoreConfig config) : config_(std::move(config)) {}

 private:
  void DoSave(const PolicyDocument& document) override {
    std::string text;
    Emit(ToJson(document), 0, &text);
    text += '\n';
    files_internal::WriteFileAtomically(config_.path, text);
  }

  PolicyDocument DoLoad() override {
    const std::string text = files_internal::ReadTextFile(config_.path);
    const Json root = Parse(text, config_.path);
    return PolicyReader(config_.path).Read(root);
  }

  std::string DoDescribe() const override { return config_.path.string(); }

  JsonPolicyStoreConfig config_;
};

}  // namespace

std::unique_ptr<PolicyStore> MakeJsonPolicyStore(JsonPolicyStoreConfig config) {
  return std::make_unique<JsonPolicyStore>(std::move(config));
}

}  // namespace boptgmm
