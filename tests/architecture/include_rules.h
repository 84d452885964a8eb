#pragma once
/// @file
/// The layering rules of bopt-gmm as data, and a scanner that checks a source
/// tree against them. Used by the architecture test; test-only code (it may
/// read files).

#include <filesystem>
#include <string>
#include <vector>

namespace boptgmm::architecture {

/// One rule: files under `directory` (relative to the tree root) whose path
/// matches `file_pattern` must not include a header matching any of
/// `forbidden_includes`, nor contain a call matching `forbidden_calls`.
struct LayerRule {
  std::string name;
  std::string directory;
  /// ECMAScript regex on the path relative to `directory` ("" = every file).
  std::string file_pattern;
  /// ECMAScript regexes on the text between <> or "" of an #include.
  std::vector<std::string> forbidden_includes;
  /// ECMAScript regexes on code lines (comments stripped), e.g. "std::cout".
  std::vector<std::string> forbidden_calls;
  std::string reason;
};

struct Violation {
  std::filesystem::path file;
  int line = 0;
  std::string text;
  std::string rule;
};

struct ScanReport {
  /// Files checked per rule, in rule order.
  std::vector<int> files_scanned;
  std::vector<Violation> violations;
  /// False when a rule scanned no files (a moved or renamed layer must not
  /// make the check pass vacuously) or when anything was violated.
  bool ok() const;
  std::string Describe(const std::vector<LayerRule>& rules) const;
};

/// The project's rules (docs/architecture.md explains each).
std::vector<LayerRule> ProjectRules();

/// Scans every C++ source/header (.h .hpp .cc .cpp) below root/rule.directory.
ScanReport Scan(const std::filesystem::path& root, const std::vector<LayerRule>& rules);

}  // namespace boptgmm::architecture
