#pragma once
/// @file
/// Finds references in the project's Markdown (README.md, docs/*.md) to files
/// that are not in the source tree: links, and names that look like repository
/// paths or source files. Test-only code (it reads files).

#include <filesystem>
#include <string>
#include <vector>

namespace boptgmm::architecture {

struct DanglingReference {
  std::filesystem::path document;  // relative to the root
  int line = 0;
  std::string reference;
};

struct ReferenceReport {
  int documents_scanned = 0;
  int references_checked = 0;
  std::vector<DanglingReference> dangling;
  /// One line per dangling reference: "docs/x.md:12: 'notes/a.md' is not in the tree".
  std::string Describe() const;
};

/// Checks README.md and docs/*.md under `root`. A reference counts as present
///  - for a Markdown link [text](target) that is not a URL or an anchor: when
///    the target exists relative to the document or to `root`;
///  - for a name with a slash ending in a source or document extension (.md,
///    .h, .cc, .inc, .cmake, .sh, .py, .xml, .dot) or starting with a top-level
///    directory of the tree: when some file or directory of the tree ends with
///    that path (docs abbreviate include paths, e.g. optimizer/sobol.h);
///  - for a bare file name with such an extension (REFERENCE.md): when some
///    file of the tree has that name.
/// Names with shell or brace patterns (*, {, $, <) and paths under build/ or
/// outside the tree (/usr/..., ~/...) are not references to the tree.
ReferenceReport CheckDocumentReferences(const std::filesystem::path& root);

}  // namespace boptgmm::architecture
