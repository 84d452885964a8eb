#include "include_rules.h"

#include <fstream>
#include <regex>
#include <sstream>

namespace boptgmm::architecture {
namespace {

const std::vector<std::string> kVendorHeaders = {
    R"(^mujoco/)", R"(^mujoco\.h$)", R"(^sqlite3\.h$)", R"(^dds/)", R"(^opencv2/)",
    R"(^apriltag)", R"(^EGL/)", R"(^GL/)", R"(^boost/program_options)", R"(^boost/graph/)", R"(^nlohmann/)"};

const std::vector<std::string> kIoHeaders = {
    R"(^fstream$)", R"(^iostream$)", R"(^istream$)", R"(^ostream$)", R"(^cstdio$)",
    R"(^stdio\.h$)", R"(^filesystem$)", R"(^thread$)", R"(^future$)", R"(^mutex$)",
    R"(^condition_variable$)", R"(^ctime$)", R"(^time\.h$)", R"(^unistd\.h$)", R"(^fcntl\.h$)",
    R"(^sys/)", R"(^boost/(filesystem|thread|asio|log|iostreams|process|interprocess)[/.])"};

std::vector<std::string> Concat(std::vector<std::string> a, const std::vector<std::string>& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

bool IsSourceFile(const std::filesystem::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".h" || ext == ".hpp" || ext == ".cc" || ext == ".cpp";
}

// Removes // and /* */ comments from one line, tracking block comments across lines.
std::string StripComments(const std::string& line, bool* in_block) {
  std::string out;
  for (std::size_t i = 0; i < line.size(); ++i) {
    if (*in_block) {
      if (line.compare(i, 2, "*/") == 0) {
        *in_block = false;
        ++i;
      }
      continue;
    }
    if (line.compare(i, 2, "//") == 0) break;
    if (line.compare(i, 2, "/*") == 0) {
      *in_block = true;
      ++i;
      continue;
    }
    out += line[i];
  }
  return out;
}

}  // namespace

bool ScanReport::ok() const {
  if (files_scanned.empty()) return false;
  for (int n : files_scanned) {
    if (n == 0) return false;
  }
  return violations.empty();
}

std::string ScanReport::Describe(const std::vector<LayerRule>& rules) const {
  std::ostringstream out;
  for (std::size_t r = 0; r < rules.size() && r < files_scanned.size(); ++r) {
    out << rules[r].name << ": " << files_scanned[r] << " files scanned"
        << (files_scanned[r] == 0 ? " (NONE: the rule checked nothing)" : "") << "\n";
  }
  for (const Violation& v : violations) {
    out << v.file.string() << ":" << v.line << ": '" << v.text << "' breaks rule '" << v.rule
        << "'\n";
  }
  return out.str();
}

std::vector<LayerRule> ProjectRules() {
  const std::vector<std::string> outer_layers = {
      R"(^boptgmm/(application|adapters|infrastructure|composition)/)"};
  return {
      {"domain is pure", "domain", "",
       Concat(Concat(kIoHeaders, kVendorHeaders), outer_layers),
       {R"(std::(cout|cerr|clog|printf|getenv|fopen|system)\b)", R"(\b(printf|fprintf|puts|getenv|fopen)\s*\()",
        R"((system_clock|steady_clock|high_resolution_clock)::now)", R"(\brandom_device\b)"},
       "the domain links Eigen and the standard library only: no I/O, clocks, threads or "
       "vendor and outer-layer headers"},
      {"application speaks domain types", "application", "", 
       Concat(kVendorHeaders, {R"(^boptgmm/(adapters|infrastructure|composition)/)"}),
       {},
       "ports and use-cases speak domain types only; adapters are injected"},
      {"adapter headers hide vendors", "adapters", R"(/include/)",
       Concat(kVendorHeaders, {R"(^boptgmm/composition/)"}),
       {},
       "an adapter's public header is a config struct and a factory; its vendor stays private"},
      {"adapters do not reach up", "adapters", "", {R"(^boptgmm/composition/)"}, {},
       "adapters never depend on composition"},
      {"infrastructure is generic", "infrastructure", "",
       Concat(kVendorHeaders, {R"(^boptgmm/(adapters|composition)/)"}),
       {},
       "infrastructure is vendor-free and knows no adapters"},
  };
}

ScanReport Scan(const std::filesystem::path& root, const std::vector<LayerRule>& rules) {
  namespace fs = std::filesystem;
  static const std::regex kInclude(R"(^\s*#\s*include\s*[<"]([^>"]+)[>"])");
  ScanReport report;
  for (const LayerRule& rule : rules) {
    int scanned = 0;
    const fs::path dir = root / rule.directory;
    std::vector<std::regex> includes, calls;
    for (const auto& p : rule.forbidden_includes) includes.emplace_back(p);
    for (const auto& p : rule.forbidden_calls) calls.emplace_back(p);
    const std::regex file_filter(rule.file_pattern.empty() ? ".*" : rule.file_pattern);
    if (fs::is_directory(dir)) {
      for (const auto& entry : fs::recursive_directory_iterator(dir)) {
        if (!entry.is_regular_file() || !IsSourceFile(entry.path())) continue;
        std::string relative = "/";
        relative += fs::relative(entry.path(), dir).generic_string();
        if (!std::regex_search(relative, file_filter)) continue;
        ++scanned;
        std::ifstream in(entry.path());
        std::string line;
        bool in_block = false;
        for (int number = 1; std::getline(in, line); ++number) {
          const std::string code = StripComments(line, &in_block);
          std::smatch m;
          if (std::regex_search(code, m, kInclude)) {
            const std::string header = m[1].str();
            for (const auto& re : includes) {
              if (std::regex_search(header, re)) {
                std::string text = "#include ";
                text += header;
                report.violations.push_back({entry.path(), number, text, rule.name});
                break;
              }
            }
            continue;
          }
          for (const auto& re : calls) {
            if (std::regex_search(code, re)) {
              report.violations.push_back({entry.path(), number, code, rule.name});
              break;
            }
          }
        }
      }
    }
    report.files_scanned.push_back(scanned);
  }
  return report;
}

}  // namespace boptgmm::architecture
