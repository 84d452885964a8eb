#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "doc_references.h"
#include "scratch_tree.h"

namespace fs = std::filesystem;
using boptgmm::architecture::CheckDocumentReferences;
using boptgmm::architecture::ScratchTree;

TEST_CASE("README.md and docs/*.md point only at files in the repository", "[architecture]") {
  const auto report = CheckDocumentReferences(BOPTGMM_SOURCE_DIR);
  INFO(report.Describe());
  CHECK(report.documents_scanned >= 5);
  CHECK(report.references_checked >= 100);  // the check really looked at something
  CHECK(report.dangling.empty());
}

TEST_CASE("the reference check finds each kind of dangling reference", "[architecture]") {
  ScratchTree tree;
  tree.Write("domain/include/boptgmm/domain/optimizer/sobol.h", "");
  tree.Write("docs/gmm.md", "");
  tree.Write("scripts/setup.sh", "");
  tree.Write("README.md",
             "See [the GMM notes](docs/gmm.md), `scripts/setup.sh`, optimizer/sobol.h and sobol.h;\n"
             "https://example.org/notes/x.md, m/s, build/bin/bopt-gmm, /usr/bin/python3 and\n"
             "tests/domain/test_{a,b}.cc are no references to the tree.\n");
  tree.Write("docs/usage.md",
             "Facts are in REFERENCE.md (see notes/em4.md), [missing](other.md),\n"
             "scripts/gone.sh and domain/src/\n");
  const auto report = CheckDocumentReferences(tree.root());
  INFO(report.Describe());
  CHECK(report.documents_scanned == 3);
  REQUIRE(report.dangling.size() == 5);
  // Per line, links first, then names.
  CHECK(report.dangling[0].reference == "other.md");
  CHECK(report.dangling[0].document == fs::path("docs/usage.md"));
  CHECK(report.dangling[0].line == 1);
  CHECK(report.dangling[1].reference == "REFERENCE.md");
  CHECK(report.dangling[2].reference == "notes/em4.md");
  CHECK(report.dangling[3].reference == "scripts/gone.sh");
  CHECK(report.dangling[4].reference == "domain/src");
}
