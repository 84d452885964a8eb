// Point CSV reader and velocity CSV writers.

#include <sys/stat.h>
#include <unistd.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>
#include <vector>
#include <algorithm>

#include <catch2/catch.hpp>

#include "adapters/scratch_mount.h"
#include "adapters/temp_dir.h"
#include "application/fakes.h"
#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/adapters/files/point_csv.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/errors.h"
#include "support/numeric_csv.h"

namespace boptgmm {
namespace {

using testing::MessageContains;
using testing::TempDir;
using testing::WriteText;

Eigen::MatrixXd AwkwardVelocities() {
  Eigen::MatrixXd v(4, 3);
  v << 0.1 + 0.2, 1.0 / 3.0, -2.0 / 3.0,  //
      5e-324, -0.0, std::numeric_limits<double>::max(),  //
      1e-300, 123456789.123456789, -1e22,  //
      0.0, 1.0, -1.0;
  return v;
}

TEST_CASE("point CSV reader reads a header and rows", "[adapters][files][point_csv]") {
  TempDir dir;
  WriteText(dir / "p.csv", "x,y,z,\n");  // a trailing comma is an empty column name
  CHECK_THROWS_MATCHES(MakePointCsvReader({.path = dir / "p.csv"})->Load(3), FileFormatError,
                       MessageContains("line 1, column 4: empty column name"));

  WriteText(dir / "p.csv", "x,y,z\n0.1,0.2,0.3\r\n\n-1,+2,3e-3\n");
  const Eigen::MatrixXd points = MakePointCsvReader({.path = dir / "p.csv"})->Load(3);
  REQUIRE(points.rows() == 2);
  CHECK(points(0, 0) == 0.1);
  CHECK(points(0, 2) == 0.3);
  CHECK(points(1, 1) == 2.0);
  CHECK(points(1, 2) == 3e-3);

  WriteText(dir / "only-header.csv", "a,b\n");
  CHECK(MakePointCsvReader({.path = dir / "only-header.csv"})->Load(2).rows() == 0);
}

TEST_CASE("point CSV header: any non-empty names, unless every field is a number",
          "[adapters][files][point_csv]") {
  TempDir dir;
  // A name that happens to be a number is still a name when another is not.
  for (const char* header : {"x,1,z", "1,2,y", "s1,2.5,-3", "inf,nan,z"}) {
    INFO(header);
    WriteText(dir / "p.csv", std::string(header) + "\n0.5,-1,2\n");
    const Eigen::MatrixXd points = MakePointCsvReader({.path = dir / "p.csv"})->Load(3);
    REQUIRE(points.rows() == 1);
    CHECK(points(0, 0) == 0.5);
    CHECK(points(0, 1) == -1.0);
    CHECK(points(0, 2) == 2.0);
  }
  // Every field a number: data where the header should be.
  for (const char* first : {"0.1,0.2,0.3", "1,+2,3e-3", "inf,1,2"}) {
    INFO(first);
    WriteText(dir / "p.csv", std::string(first) + "\n");
    CHECK_THROWS_MATCHES(MakePointCsvReader({.path = dir / "p.csv"})->Load(3), FileFormatError,
                         MessageContains("line 1, column 1: expected a header line naming the 3 "
                                         "columns (e.g. x,y,z), got a line of numbers"));
  }
}

TEST_CASE("point CSV reader names file, line and column of every problem",
          "[adapters][files][point_csv]") {
  const struct {
    const char* what;
    std::string text;
    const char* message;
  } cases[] = {
      {"empty", "", "line 1: the file is empty; expected a header such as x,y,z"},
      {"no header", "0.1,0.2,0.3\n",
       "line 1, column 1: expected a header line naming the 3 columns (e.g. x,y,z), got a line "
       "of numbers"},
      // Before the byte check, a NUL inside a column name passed unnoticed.
      {"NUL byte", std::string("x,y,z\0\n1,2,3\n", 13),
       "byte offset 5 (line 1, column 6): control byte 0x00 (NUL) cannot appear in a text file; "
       "the file is damaged"},
      {"other control byte", "x,y,z\n1,2\x1b,3\n",
       "byte offset 9 (line 2, column 4): control byte 0x1B cannot appear in a text file; the "
       "file is damaged"},
      {"too few columns", "x,y\n1,2\n",
       "line 1: the header has 2 columns, the policy's state has 3 (e.g. x,y,z)"},
      {"too many columns", "x,y,z,w\n", "line 1: the header has 4 columns, the policy's state has 3 (e.g. x,y,z)"},
      {"bad number", "x,y,z\n1,2,3\n1,two,3\n", "line 3, column 2 (y): \"two\" is not a finite number"},
      {"infinite", "x,y,z\n-inf,2,3\n", "line 2, column 1 (x): \"-inf\" is not a finite number"},
      {"missing field", "x,y,z\n1,2\n", "line 2, column 3 (z): missing field; the row has 2 fields, the header 3"},
      {"extra field", "x,y,z\n1,2,3,4\n", "line 2, column 4: unexpected extra field; the header has 3 columns"},
  };
  TempDir dir;
  for (const auto& c : cases) {
    INFO(c.what);
    const std::filesystem::path path = dir / "points.csv";
    WriteText(path, c.text);
    CHECK_THROWS_MATCHES(MakePointCsvReader({.path = path})->Load(3), FileFormatError,
                         Catch::Matchers::Message(path.string() + ": " + c.message));
  }
  CHECK_THROWS_AS(MakePointCsvReader({.path = dir / "nope.csv"})->Load(3), FileAccessError);
}

TEST_CASE("velocity CSV writers print every double so it reads back bit-exactly",
          "[adapters][files][velocity_csv]") {
  TempDir dir;
  const Eigen::MatrixXd v = AwkwardVelocities();
  std::string header;

  MakeVelocityCsvWriter({.path = dir / "v.csv"})->Write(v);
  const std::string file_text = testing::ReadText(dir / "v.csv");
  CHECK(BitEqual(testing::ParseNumericCsv(file_text, &header), v));
  CHECK(header == "vx,vy,vz");

  std::ostringstream out;
  MakeVelocityCsvStreamWriter(out, "<stdout>")->Write(v);
  CHECK(out.str() == file_text);

  // Other state dimensions get other names.
  std::ostringstream two;
  MakeVelocityCsvStreamWriter(two, "two")->Write(Eigen::MatrixXd::Ones(1, 2));
  CHECK(two.str() == "vx,vy\n1,1\n");
  std::ostringstream four;
  MakeVelocityCsvStreamWriter(four, "four")->Write(Eigen::MatrixXd::Zero(1, 4));
  CHECK(four.str() == "v1,v2,v3,v4\n0,0,0,0\n");
}

TEST_CASE("velocity CSV writers report failures", "[adapters][files][velocity_csv]") {
  TempDir dir;
  WriteText(dir / "file", "");
  CHECK_THROWS_MATCHES(MakeVelocityCsvWriter({.path = dir / "file" / "v.csv"})->Write(
                           AwkwardVelocities()),
                       FileAccessError, MessageContains("Not a directory"));
  std::ostringstream broken;
  broken.setstate(std::ios::badbit);
  CHECK_THROWS_MATCHES(MakeVelocityCsvStreamWriter(broken, "<stdout>")->Write(AwkwardVelocities()),
                       FileAccessError,
                       Catch::Matchers::Message("<stdout>: cannot write the velocities"));
}

// Velocities whose CSV is far larger than `bytes`.
Eigen::MatrixXd ManyVelocities(std::size_t bytes) {
  const auto rows = static_cast<Eigen::Index>(bytes / 16);
  return Eigen::MatrixXd::Constant(rows, 3, 1.0 / 3.0);
}

// The directory holds exactly `names` (no temporary file left behind).
void CheckEntries(const std::filesystem::path& directory, std::vector<std::string> names) {
  std::vector<std::string> have;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    have.push_back(entry.path().filename().string());
  }
  std::sort(have.begin(), have.end());
  std::sort(names.begin(), names.end());
  CHECK(have == names);
}

TEST_CASE("velocity CSV writer refuses a non-finite velocity before writing",
          "[adapters][files][velocity_csv]") {
  TempDir dir;
  WriteText(dir / "v.csv", "old\n");
  Eigen::MatrixXd v = AwkwardVelocities();
  v(2, 1) = -std::numeric_limits<double>::infinity();
  CHECK_THROWS_MATCHES(MakeVelocityCsvWriter({.path = dir / "v.csv"})->Write(v), InvalidArgument,
                       Catch::Matchers::Message("velocity CSV: row 3, column 2 is not finite; the "
                                                "format holds finite numbers only"));
  std::ostringstream out;
  v(2, 1) = std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_AS(MakeVelocityCsvStreamWriter(out, "<stdout>")->Write(v), InvalidArgument);
  CHECK(out.str().empty());
  CHECK(testing::ReadText(dir / "v.csv") == "old\n");
  CheckEntries(dir.path(), {"v.csv"});
}

TEST_CASE("velocity CSV writer: every failed write names the reason, keeps the old file and "
          "leaves no temporary file",
          "[adapters][files][velocity_csv][atomic]") {
  TempDir dir;
  SECTION("the target is a directory") {
    std::filesystem::create_directory(dir / "v.csv");
    WriteText(dir / "v.csv" / "keep", "k");
    CHECK_THROWS_MATCHES(MakeVelocityCsvWriter({.path = dir / "v.csv"})->Write(AwkwardVelocities()),
                         FileAccessError,
                         Catch::Matchers::Message((dir / "v.csv").string() +
                                                  ": cannot write: Is a directory"));
    CHECK(testing::ReadText(dir / "v.csv" / "keep") == "k");
    CheckEntries(dir.path(), {"v.csv"});
    CheckEntries(dir / "v.csv", {"keep"});
  }
  SECTION("the target is an SQLite database") {
    const std::string database = std::string("SQLite format 3\0", 16) + "pages";
    WriteText(dir / "runs.db", database);
    CHECK_THROWS_MATCHES(MakeVelocityCsvWriter({.path = dir / "runs.db"})->Write(AwkwardVelocities()),
                         FileAccessError,
                         MessageContains("runs.db: cannot write: it is an SQLite database"));
    CHECK(testing::ReadText(dir / "runs.db") == database);
    CheckEntries(dir.path(), {"runs.db"});
  }
  SECTION("the directory is not writable") {
    const std::filesystem::path sub = dir / "sub";
    std::filesystem::create_directory(sub);
    std::string reason;
    // Root ignores permissions: a read-only file system stops it.
    testing::ScratchMount mount(sub, 1 << 16);
    if (::geteuid() == 0) {
      if (!mount.mounted()) {
        WARN("skipped: " << mount.why());
        return;
      }
      WriteText(sub / "v.csv", "old\n");
      REQUIRE(mount.MakeReadOnly());
      reason = "Read-only file system";
    } else {
      WriteText(sub / "v.csv", "old\n");
      REQUIRE(::chmod(sub.c_str(), 0555) == 0);
      reason = "Permission denied";
    }
    CHECK_THROWS_MATCHES(MakeVelocityCsvWriter({.path = sub / "v.csv"})->Write(AwkwardVelocities()),
                         FileAccessError,
                         Catch::Matchers::Message((sub / "v.csv").string() +
                                                  ": cannot write: creating a temporary file in '" +
                                                  sub.string() + "' failed: " + reason));
    CHECK(testing::ReadText(sub / "v.csv") == "old\n");
    CheckEntries(sub, {"v.csv"});
    ::chmod(sub.c_str(), 0755);
  }
  SECTION("the disk is full") {
    const std::filesystem::path sub = dir / "small";
    testing::ScratchMount mount(sub, 1 << 15);
    if (!mount.mounted()) {
      WARN("skipped: " << mount.why());
      return;
    }
    WriteText(sub / "v.csv", "old\n");
    CHECK_THROWS_MATCHES(
        MakeVelocityCsvWriter({.path = sub / "v.csv"})->Write(ManyVelocities(1 << 17)),
        FileAccessError,
        Catch::Matchers::Message((sub / "v.csv").string() +
                                 ": cannot write: No space left on device"));
    CHECK(testing::ReadText(sub / "v.csv") == "old\n");
    CheckEntries(sub, {"v.csv"});
  }
  SECTION("a device that is full (/dev/full) is written in place and fails") {
    CHECK_THROWS_MATCHES(MakeVelocityCsvWriter({.path = "/dev/full"})->Write(AwkwardVelocities()),
                         FileAccessError,
                         Catch::Matchers::Message("/dev/full: cannot write: No space left on "
                                                  "device"));
    struct stat info {};
    REQUIRE(::stat("/dev/full", &info) == 0);
    CHECK(S_ISCHR(info.st_mode));
  }
}

TEST_CASE("velocity CSV writer replaces the file a symlink points to and keeps the link",
          "[adapters][files][velocity_csv][atomic]") {
  TempDir dir;
  std::filesystem::create_directory(dir / "real");
  WriteText(dir / "real" / "v.csv", "old\n");
  std::filesystem::create_symlink("real/v.csv", dir / "link.csv");
  MakeVelocityCsvWriter({.path = dir / "link.csv"})->Write(Eigen::MatrixXd::Ones(1, 3));
  CHECK(std::filesystem::is_symlink(dir / "link.csv"));
  CHECK(testing::ReadText(dir / "real" / "v.csv") == "vx,vy,vz\n1,1,1\n");
  CheckEntries(dir.path(), {"link.csv", "real"});
  CheckEntries(dir / "real", {"v.csv"});
}

}  // namespace
}  // namespace boptgmm
