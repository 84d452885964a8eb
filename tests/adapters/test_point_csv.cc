// Point CSV reader and velocity CSV writers.

#include <charconv>
#include <cmath>
#include <limits>
#include <sstream>

#include <catch2/catch.hpp>

#include "adapters/temp_dir.h"
#include "application/fakes.h"
#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/adapters/files/point_csv.h"
#include "boptgmm/domain/bits.h"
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

TEST_CASE("point CSV reader names file, line and column of every problem",
          "[adapters][files][point_csv]") {
  const struct {
    const char* what;
    const char* text;
    const char* message;
  } cases[] = {
      {"empty", "", "line 1: the file is empty; expected a header such as x,y,z"},
      {"no header", "0.1,0.2,0.3\n",
       "line 1, column 1: expected a header line naming the 3 columns (e.g. x,y,z), got a number"},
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

}  // namespace
}  // namespace boptgmm
