#pragma once
// What every bopt-gmm sub-command shares: option parsing with --help,
// --config and --log-level, the error-to-exit-code boundary, and output
// formatting. Only composition knows Boost.program_options.

#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <boost/program_options.hpp>

#include "boptgmm/application/ports/policy_store.h"
#include "boptgmm/domain/errors.h"
#include "boptgmm/domain/stability.h"
#include "boptgmm/infrastructure/log.h"

namespace boptgmm::cli {

namespace po = boost::program_options;

/// Exit codes of every command.
inline constexpr int kExitSuccess = 0;
inline constexpr int kExitFailure = 1;  // bad input file, numerical failure, I/O
inline constexpr int kExitUsage = 2;    // unknown flag, bad or missing value

/// A flag or config-file value the user got wrong (exit code 2).
class UsageError : public Error {
 public:
  using Error::Error;
};

/// Static description of a command, for --help.
struct CommandInfo {
  std::string name;      // e.g. "fit"
  std::string synopsis;  // e.g. "--demos FILE --components K --out FILE [options]"
  std::string summary;   // one paragraph
};

/// A parsed command line.
struct Invocation {
  po::variables_map values;
  /// argv joined (shell-quoted where needed), recorded in provenance.
  std::string command_line;
  /// The --log-level threshold.
  LogLevel log_level = LogLevel::kWarning;
  /// True when --help was given and the usage has been printed.
  bool help_printed = false;
};

/// Parses argv (argv[0] is the command name) against `options` plus --help,
/// --config FILE and --log-level. Values from the config file fill in only
/// what the command line left unset. Prints the usage on --help.
/// @throws UsageError for unknown options, bad or missing values.
/// @throws ExternalError when the config file cannot be read.
Invocation Parse(const CommandInfo& info, const po::options_description& options, int argc,
                 char** argv);

/// Runs `body` and turns exceptions into one line on stderr
/// ("bopt-gmm <command>: error: <message>") and an exit code.
int RunGuarded(std::string_view command, const std::function<int()>& body);

/// The value of a required/defaulted option.
template <typename T>
T Get(const Invocation& invocation, const char* name) {
  return invocation.values[name].as<T>();
}

/// Strict non-negative integer (Boost would wrap "-1" around).
std::uint64_t ParseSeed(const std::string& text, const char* option);

/// "text" or "json"; anything else is a UsageError.
bool IsJsonFormat(const std::string& format);

/// Throws UsageError naming the option unless `value` is finite.
double RequireFinite(double value, const char* option);

/// Provenance of a policy made by this invocation: software version, the
/// current UTC time and the command line (the use-case adds demo file and seed).
Provenance CommandProvenance(const Invocation& invocation);

/// "stability: stable: ..." or "stability: not guaranteed: ... component(s) 1, 3".
std::string StabilityLine(const StabilityReport& report);

/// ISO 8601 UTC now, e.g. "2024-05-01T12:00:00.123Z".
std::string UtcNow();

/// The software version, e.g. "0.1.0".
std::string_view SoftwareVersion();

/// `value` with `significant` digits, locale-independent ("0.0123", "-1.5e+04").
std::string Format(double value, int significant = 6);

/// "(a, b, c)" with Format() entries.
std::string FormatVector(const Eigen::VectorXd& values, int significant = 4);

/// The shortest text that reads back to the same double.
std::string FormatExact(double value);

/// `arg` as one shell word: unchanged when it holds only safe characters,
/// else in single quotes.
std::string ShellQuote(std::string_view arg);

/// A compact one-line JSON writer for command output (nlohmann_json stays
/// private to the files adapter). Numbers are written exactly; non-finite
/// ones as null.
class JsonOut {
 public:
  JsonOut& BeginObject();
  JsonOut& EndObject();
  JsonOut& BeginArray();
  JsonOut& EndArray();
  JsonOut& Key(std::string_view key);
  JsonOut& Number(double value);
  JsonOut& Integer(long long value);
  JsonOut& Unsigned(std::uint64_t value);
  JsonOut& Bool(bool value);
  JsonOut& String(std::string_view value);
  JsonOut& NumberArray(const Eigen::VectorXd& values);
  JsonOut& NumberArray(const std::vector<double>& values);
  const std::string& str() const { return text_; }

 private:
  void Separate();
  std::string text_;
  std::vector<bool> first_;  // per open container: no element written yet
  bool after_key_ = false;
};

}  // namespace boptgmm::cli
