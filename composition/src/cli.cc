#include "cli.h"

#include <charconv>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>

#include "boptgmm/adapters/files/file_error.h"

namespace boptgmm::cli {

std::string ShellQuote(std::string_view arg) {
  const bool plain = !arg.empty() && arg.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789-_./=:,+@%") == std::string_view::npos;
  if (plain) return std::string(arg);
  std::string quoted(1, '\'');
  for (char c : arg) {
    if (c == '\'') {
      quoted += "'\\''";
    } else {
      quoted += c;
    }
  }
  quoted += '\'';
  return quoted;
}

namespace {

std::string JoinCommandLine(int argc, char** argv) {
  std::string line = "bopt-gmm";
  for (int i = 0; i < argc; ++i) {
    line += ' ';
    line += ShellQuote(argv[i]);
  }
  return line;
}

// Messages must stay on one line however an exception phrased them.
std::string OneLine(std::string_view text) {
  std::string line;
  for (char c : text) line += (c == '\n' || c == '\r') ? ' ' : c;
  return line;
}

void PrintUsage(const CommandInfo& info, const po::options_description& options,
                std::ostream& out) {
  out << "usage: bopt-gmm " << info.name << " " << info.synopsis << "\n\n"
      << info.summary << "\n\n"
      << options << "\n"
      << "Every option can also be set in the --config file as 'name = value' (one per\n"
         "line, without the leading dashes); flags on the command line override it.\n";
}

}  // namespace

Invocation Parse(const CommandInfo& info, const po::options_description& options, int argc,
                 char** argv) {
  po::options_description common("Common options");
  common.add_options()
      ("help,h", "print this help and exit")
      ("config", po::value<std::string>()->value_name("FILE"),
       "read further options from FILE ('name = value' lines)")
      ("log-level", po::value<std::string>()->value_name("LEVEL")->default_value("warning"),
       "debug, info, warning, error or off; log lines go to stderr");
  po::options_description on_command_line;
  on_command_line.add(options).add(common);
  // A config file may set the command's options and the log level.
  po::options_description in_config_file;
  in_config_file.add(options);
  in_config_file.add_options()("log-level", po::value<std::string>());

  Invocation invocation;
  invocation.command_line = JoinCommandLine(argc, argv);
  try {
    // An empty positional description makes stray words an error instead of
    // silently ignored.
    const po::positional_options_description no_positionals;
    po::store(po::command_line_parser(argc, argv)
                  .options(on_command_line)
                  .positional(no_positionals)
                  .run(),
              invocation.values);
  } catch (const po::error& e) {
    throw UsageError(e.what());
  }
  if (invocation.values.count("help")) {
    PrintUsage(info, on_command_line, std::cout);
    invocation.help_printed = true;
    return invocation;
  }
  if (invocation.values.count("config")) {
    const std::string path = invocation.values["config"].as<std::string>();
    // A directory opens as a stream that reads nothing: refuse it rather
    // than run on the defaults.
    std::error_code ec;
    if (std::filesystem::is_directory(path, ec)) {
      throw FileAccessError(path, "cannot open the config file: it is a directory");
    }
    std::ifstream file(path);
    if (!file) throw FileAccessError(path, "cannot open the config file");
    std::ostringstream text;
    text << file.rdbuf();
    if (file.bad()) throw FileAccessError(path, "cannot read the config file");
    std::istringstream lines(text.str());
    try {
      // store() keeps values already set, so the command line wins.
      po::store(po::parse_config_file(lines, in_config_file), invocation.values);
    } catch (const po::error& e) {
      throw UsageError("config file " + path + ": " + e.what());
    }
  }
  try {
    po::notify(invocation.values);
  } catch (const po::error& e) {
    throw UsageError(e.what());
  }
  const std::string level = invocation.values["log-level"].as<std::string>();
  const std::optional<LogLevel> parsed = ParseLogLevel(level);
  if (!parsed) {
    throw UsageError("--log-level: '" + level +
                     "' is not one of debug, info, warning, error, off");
  }
  invocation.log_level = *parsed;
  return invocation;
}

int RunGuarded(std::string_view command, const std::function<int()>& body) {
  const std::string prefix = "bopt-gmm " + std::string(command) + ": error: ";
  try {
    return body();
  } catch (const UsageError& e) {
    std::cerr << prefix << OneLine(e.what()) << " (see 'bopt-gmm " << command << " --help')\n";
    return kExitUsage;
  } catch (const Error& e) {
    std::cerr << prefix << OneLine(e.what()) << "\n";
    return kExitFailure;
  } catch (const std::exception& e) {
    // Not thrown on purpose (e.g. std::bad_alloc): still one line, still failure.
    std::cerr << prefix << "unexpected failure: " << OneLine(e.what()) << "\n";
    return kExitFailure;
  }
}

std::uint64_t ParseSeed(const std::string& text, const char* option) {
  std::uint64_t value = 0;
  const char* end = text.data() + text.size();
  const auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (text.empty() || ec != std::errc() || ptr != end) {
    throw UsageError(std::string(option) + ": '" + text +
                     "' is not an integer in [0, 18446744073709551615]");
  }
  return value;
}

bool IsJsonFormat(const std::string& format) {
  if (format == "json") return true;
  if (format == "text") return false;
  throw UsageError("--format: '" + format + "' is not one of text, json");
}

double RequireFinite(double value, const char* option) {
  if (!std::isfinite(value)) {
    throw UsageError(std::string(option) + ": " + FormatExact(value) + " is not finite");
  }
  return value;
}

Provenance CommandProvenance(const Invocation& invocation) {
  Provenance provenance;
  provenance.software_version = std::string(SoftwareVersion());
  provenance.created_utc = UtcNow();
  provenance.command = invocation.command_line;
  return provenance;
}

std::string StabilityLine(const StabilityReport& report) {
  if (report.all_negative_definite) {
    return "stability: stable: A_k + A_k^T is negative definite for all " +
           std::to_string(report.components.size()) + " components";
  }
  std::string failing;
  for (std::size_t k = 0; k < report.components.size(); ++k) {
    if (report.components[k].negative_definite) continue;
    if (!failing.empty()) failing += ", ";
    failing += std::to_string(k);
  }
  return "stability: not guaranteed: A_k + A_k^T is not negative definite for component(s) " +
         failing;
}

std::string UtcNow() { return FormatUtcMilliseconds(std::chrono::system_clock::now()); }

std::string_view SoftwareVersion() { return BOPTGMM_VERSION; }

std::string Format(double value, int significant) {
  if (!std::isfinite(value)) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
  char buffer[64];
  const auto [ptr, ec] =
      std::to_chars(buffer, buffer + sizeof(buffer), value, std::chars_format::general,
                    significant);
  return std::string(buffer, ptr);
}

std::string FormatVector(const Eigen::VectorXd& values, int significant) {
  std::string text = "(";
  for (Eigen::Index i = 0; i < values.size(); ++i) {
    if (i) text += ", ";
    text += Format(values(i), significant);
  }
  return text + ")";
}

std::string FormatExact(double value) {
  if (!std::isfinite(value)) return Format(value);
  char buffer[64];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, ptr);
}

void JsonOut::Separate() {
  if (after_key_) {
    after_key_ = false;
    return;
  }
  if (!first_.empty()) {
    if (!first_.back()) text_ += ',';
    first_.back() = false;
  }
}

JsonOut& JsonOut::BeginObject() {
  Separate();
  text_ += '{';
  first_.push_back(true);
  return *this;
}

JsonOut& JsonOut::EndObject() {
  text_ += '}';
  first_.pop_back();
  return *this;
}

JsonOut& JsonOut::BeginArray() {
  Separate();
  text_ += '[';
  first_.push_back(true);
  return *this;
}

JsonOut& JsonOut::EndArray() {
  text_ += ']';
  first_.pop_back();
  return *this;
}

JsonOut& JsonOut::Key(std::string_view key) {
  String(key);
  text_ += ':';
  after_key_ = true;
  return *this;
}

JsonOut& JsonOut::Number(double value) {
  Separate();
  text_ += std::isfinite(value) ? FormatExact(value) : "null";
  return *this;
}

JsonOut& JsonOut::Integer(long long value) {
  Separate();
  text_ += std::to_string(value);
  return *this;
}

JsonOut& JsonOut::Unsigned(std::uint64_t value) {
  Separate();
  text_ += std::to_string(value);
  return *this;
}

JsonOut& JsonOut::Bool(bool value) {
  Separate();
  text_ += value ? "true" : "false";
  return *this;
}

JsonOut& JsonOut::String(std::string_view value) {
  Separate();
  text_ += '"';
  for (const char c : value) {
    switch (c) {
      case '"': text_ += "\\\""; break;
      case '\\': text_ += "\\\\"; break;
      case '\n': text_ += "\\n"; break;
      case '\r': text_ += "\\r"; break;
      case '\t': text_ += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char escape[8];
          std::snprintf(escape, sizeof(escape), "\\u%04x", static_cast<unsigned>(c));
          text_ += escape;
        } else {
          text_ += c;
        }
    }
  }
  text_ += '"';
  return *this;
}

JsonOut& JsonOut::NumberArray(const Eigen::VectorXd& values) {
  BeginArray();
  for (Eigen::Index i = 0; i < values.size(); ++i) Number(values(i));
  return EndArray();
}

JsonOut& JsonOut::NumberArray(const std::vector<double>& values) {
  BeginArray();
  for (double value : values) Number(value);
  return EndArray();
}

}  // namespace boptgmm::cli
