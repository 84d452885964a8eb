#include "doc_references.h"

#include <algorithm>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string_view>

namespace boptgmm::architecture {

namespace fs = std::filesystem;

namespace {

// Every file and directory of the tree, as generic relative paths, skipping
// version control and build trees (a directory holding CMakeCache.txt).
std::vector<std::string> TreePaths(const fs::path& root) {
  std::vector<std::string> paths;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator();
       ++it) {
    const fs::path& path = it->path();
    if (it->is_directory() &&
        (path.filename() == ".git" || fs::exists(path / "CMakeCache.txt"))) {
      it.disable_recursion_pending();
      continue;
    }
    paths.push_back(fs::relative(path, root).generic_string());
  }
  return paths;
}

bool EndsWithPath(const std::string& path, const std::string& suffix) {
  if (path == suffix) return true;
  return path.size() > suffix.size() && path.compare(path.size() - suffix.size(), suffix.size(),
                                                     suffix) == 0 &&
         path[path.size() - suffix.size() - 1] == '/';
}

}  // namespace

std::string ReferenceReport::Describe() const {
  std::ostringstream out;
  out << documents_scanned << " documents, " << references_checked << " references checked\n";
  for (const DanglingReference& d : dangling) {
    out << d.document.generic_string() << ":" << d.line << ": '" << d.reference
        << "' is not in the tree\n";
  }
  return out.str();
}

ReferenceReport CheckDocumentReferences(const fs::path& root) {
  ReferenceReport report;
  const std::vector<std::string> tree = TreePaths(root);
  std::set<std::string> names;
  std::set<std::string> top_level;
  for (const std::string& path : tree) {
    names.insert(fs::path(path).filename().string());
    if (path.find('/') == std::string::npos && fs::is_directory(root / path)) {
      top_level.insert(path);
    }
  }

  std::vector<fs::path> documents;
  if (fs::exists(root / "README.md")) documents.push_back("README.md");
  if (fs::is_directory(root / "docs")) {
    for (const auto& entry : fs::directory_iterator(root / "docs")) {
      if (entry.path().extension() == ".md") {
        documents.push_back(fs::relative(entry.path(), root));
      }
    }
  }
  std::sort(documents.begin(), documents.end());

  static const std::regex kLink(R"(\]\(([^)\s]+)\))");
  static const std::regex kName(
      R"((^|[^\w./~$-])((?:[\w.-]+/)*[\w-][\w.-]*\.(?:md|h|hpp|cc|cpp|inc|cmake|sh|py|xml|dot)|(?:[\w.-]+/)+[\w.-]+/?)(?![\w/]))");
  for (const fs::path& document : documents) {
    ++report.documents_scanned;
    std::ifstream in(root / document);
    std::string line;
    for (int number = 1; std::getline(in, line); ++number) {
      const auto dangling = [&](const std::string& reference) {
        report.dangling.push_back({document, number, reference});
      };
      // Links.
      for (std::sregex_iterator it(line.begin(), line.end(), kLink), end; it != end; ++it) {
        std::string target = (*it)[1].str();
        if (target.find("://") != std::string::npos || target.rfind("mailto:", 0) == 0 ||
            target.front() == '#') {
          continue;
        }
        target = target.substr(0, target.find('#'));
        ++report.references_checked;
        if (!fs::exists(root / document.parent_path() / target) && !fs::exists(root / target)) {
          dangling(target);
        }
      }
      // Names that look like paths or source files, outside the link targets.
      const std::string text = std::regex_replace(line, kLink, "]()");
      for (std::sregex_iterator it(text.begin(), text.end(), kName), end; it != end; ++it) {
        // A pattern, not a name: test_{a,b}.cc, *.md, $DIR/x, <name>.h.
        const auto after = static_cast<std::size_t>(it->position(0) + it->length(0));
        if (after < text.size() && std::string_view("{*$<").find(text[after]) != std::string_view::npos) {
          continue;
        }
        std::string name = (*it)[2].str();
        while (!name.empty() && (name.back() == '.' || name.back() == '/')) name.pop_back();
        // "gmr.h/.cc" names a pair: the header stands for both.
        const std::size_t pair = name.rfind("/.");
        if (pair != std::string::npos && name.find('/', pair + 1) == std::string::npos) {
          name.erase(pair);
        }
        if (name.empty()) continue;
        const bool has_slash = name.find('/') != std::string::npos;
        const std::string first = name.substr(0, name.find('/'));
        const bool source_like = std::regex_search(
            name, std::regex(R"(\.(md|h|hpp|cc|cpp|inc|cmake|sh|py|xml|dot)$)"));
        if (has_slash && !source_like && top_level.count(first) == 0) continue;  // "m/s", "N/A"
        if (first == "build") continue;
        ++report.references_checked;
        if (!has_slash) {
          if (names.count(name) == 0) dangling(name);
          continue;
        }
        const bool found = std::any_of(tree.begin(), tree.end(), [&name](const std::string& path) {
          return EndsWithPath(path, name);
        });
        if (!found) dangling(name);
      }
    }
  }
  return report;
}

}  // namespace boptgmm::architecture
