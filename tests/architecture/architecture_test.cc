#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "include_rules.h"
#include "scratch_tree.h"

namespace fs = std::filesystem;
using boptgmm::architecture::ProjectRules;
using boptgmm::architecture::Scan;
using boptgmm::architecture::ScratchTree;

namespace {

void WriteCleanLayers(const ScratchTree& tree) {
  tree.Write("domain/include/boptgmm/domain/a.h", "#include <Eigen/Core>\n#include <vector>\n");
  tree.Write("application/src/b.cc", "#include \"boptgmm/domain/a.h\"\n");
  tree.Write("adapters/files/include/boptgmm/adapters/files/c.h", "#include <memory>\n");
  tree.Write("adapters/files/src/c.cc", "#include <nlohmann/json.hpp>\n");
  tree.Write("infrastructure/src/d.cc", "#include <thread>\n");
}

}  // namespace

TEST_CASE("the source tree obeys the layering rules", "[architecture]") {
  const auto rules = ProjectRules();
  const auto report = Scan(BOPTGMM_SOURCE_DIR, rules);
  INFO(report.Describe(rules));
  // Every rule must have looked at real files, or the check would pass vacuously.
  REQUIRE(report.files_scanned.size() == rules.size());
  for (int n : report.files_scanned) CHECK(n > 0);
  CHECK(report.violations.empty());
  CHECK(report.ok());
}

TEST_CASE("a clean scratch tree passes and a planted violation fails", "[architecture]") {
  ScratchTree tree;
  WriteCleanLayers(tree);
  const auto rules = ProjectRules();
  REQUIRE(Scan(tree.root(), rules).ok());

  SECTION("domain including <fstream>") {
    tree.Write("domain/src/bad.cc", "#include <cmath>\n  #  include <fstream>\n");
    const auto report = Scan(tree.root(), rules);
    REQUIRE_FALSE(report.ok());
    REQUIRE(report.violations.size() == 1);
    CHECK(report.violations[0].file.filename() == "bad.cc");
    CHECK(report.violations[0].line == 2);
    CHECK(report.violations[0].rule == "domain is pure");
  }
  SECTION("domain including an outer layer") {
    tree.Write("domain/src/bad.cc", "#include \"boptgmm/application/port.h\"\n");
    CHECK_FALSE(Scan(tree.root(), rules).ok());
  }
  SECTION("domain printing or reading the clock") {
    tree.Write("domain/src/bad.cc", "void f() {\n  std::cout << 1;\n}\n");
    tree.Write("domain/src/bad2.cc", "auto t = std::chrono::steady_clock::now();\n");
    const auto report = Scan(tree.root(), rules);
    CHECK(report.violations.size() == 2);
  }
  SECTION("application including a vendor header") {
    tree.Write("application/include/boptgmm/application/bad.h", "#include <sqlite3.h>\n");
    const auto report = Scan(tree.root(), rules);
    REQUIRE(report.violations.size() == 1);
    CHECK(report.violations[0].rule == "application speaks domain types");
  }
  SECTION("an adapter's public header leaking its vendor") {
    tree.Write("adapters/files/include/boptgmm/adapters/files/bad.h",
               "#include <nlohmann/json.hpp>\n");
    const auto report = Scan(tree.root(), rules);
    REQUIRE(report.violations.size() == 1);
    CHECK(report.violations[0].rule == "adapter headers hide vendors");
  }
  SECTION("commented-out includes are not violations") {
    tree.Write("domain/src/ok.cc", "// #include <fstream>\n/* std::cout\n #include <iostream> */\n");
    CHECK(Scan(tree.root(), rules).ok());
  }
}

TEST_CASE("the check refuses to pass when it scanned no files", "[architecture]") {
  ScratchTree tree;
  const auto rules = ProjectRules();
  const auto empty = Scan(tree.root(), rules);
  CHECK(empty.violations.empty());
  CHECK_FALSE(empty.ok());

  // One layer missing is enough to fail.
  WriteCleanLayers(tree);
  fs::remove_all(tree.root() / "infrastructure");
  CHECK_FALSE(Scan(tree.root(), rules).ok());
}
