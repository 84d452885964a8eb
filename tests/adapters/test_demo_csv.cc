// Demo CSV reader and writer: bit-exact round trips and one precise message
// per malformed input.

#include <cmath>
#include <limits>

#include <catch2/catch.hpp>

#include "adapters/temp_dir.h"
#include "application/fakes.h"
#include "boptgmm/adapters/files/demo_csv.h"
#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/domain/bits.h"
#include "boptgmm/domain/random.h"

namespace boptgmm {
namespace {

using testing::MessageContains;
using testing::TempDir;
using testing::WriteText;

// Awkward doubles: non-terminating binaries, extremes, signed zero, subnormals.
std::vector<Demonstration> AwkwardDemos(bool with_velocities) {
  RandomEngine rng(3);
  std::vector<Demonstration> demos;
  for (int d = 0; d < 3; ++d) {
    const int n = 4 + d;
    Demonstration demo;
    demo.times.resize(n);
    demo.positions.resize(n, 3);
    for (int i = 0; i < n; ++i) {
      demo.times(i) = i / 30.0 + d * 1e-17;
      for (int c = 0; c < 3; ++c) demo.positions(i, c) = StandardNormal(rng) / 3.0;
    }
    demo.positions(0, 0) = 0.1 + 0.2;
    demo.positions(0, 1) = -0.0;
    demo.positions(0, 2) = 5e-324;
    demo.positions(1, 0) = std::numeric_limits<double>::max();
    demo.positions(1, 1) = -std::numeric_limits<double>::min();
    demo.positions(1, 2) = 1e-300;
    if (with_velocities) {
      demo.velocities = Eigen::MatrixXd(n, 3);
      for (int i = 0; i < n; ++i) {
        for (int c = 0; c < 3; ++c) (*demo.velocities)(i, c) = StandardNormal(rng) * 1e5;
      }
    }
    demos.push_back(demo);
  }
  return demos;
}

void CheckSameDemos(const std::vector<Demonstration>& a, const std::vector<Demonstration>& b) {
  REQUIRE(a.size() == b.size());
  for (std::size_t d = 0; d < a.size(); ++d) {
    REQUIRE(a[d].times.size() == b[d].times.size());
    REQUIRE(a[d].positions.rows() == b[d].positions.rows());
    REQUIRE(a[d].velocities.has_value() == b[d].velocities.has_value());
    for (Eigen::Index i = 0; i < a[d].times.size(); ++i) {
      CHECK(BitEqual(a[d].times(i), b[d].times(i)));
      for (int c = 0; c < 3; ++c) {
        CHECK(BitEqual(a[d].positions(i, c), b[d].positions(i, c)));
        if (a[d].velocities) CHECK(BitEqual((*a[d].velocities)(i, c), (*b[d].velocities)(i, c)));
      }
    }
  }
}

TEST_CASE("demo CSV round trip is bit-exact", "[adapters][files][demo_csv]") {
  TempDir dir;
  const bool with_velocities = GENERATE(false, true);
  const std::vector<Demonstration> demos = AwkwardDemos(with_velocities);
  MakeDemoCsvWriter({.path = dir / "demos.csv"})->Save(demos);
  const std::string text = testing::ReadText(dir / "demos.csv");
  CHECK(text.rfind(with_velocities ? "demo,t,x,y,z,vx,vy,vz\n" : "demo,t,x,y,z\n", 0) == 0);
  CheckSameDemos(MakeDemoCsvReader({.path = dir / "demos.csv"})->Load(), demos);
  // -0.0 keeps its sign through the text.
  CHECK(text.find(",-0,") != std::string::npos);
}

TEST_CASE("demo CSV reader: extra columns, spaces, CRLF, blank lines and '+'",
          "[adapters][files][demo_csv]") {
  TempDir dir;
  WriteText(dir / "d.csv",
            "demo, t ,x,y,z,vx,vy,vz,fx,joint\r\n"
            "\r\n"
            "7,0,+1,2,3,0.5,0.25,0,99,x\r\n"
            "7, 0.5 ,1.5,2,3,1e-3,-2,0,99,whatever\r\n"
            "\n"
            "-2,0,0,0,0,0,0,0,,\n"
            "-2,1,0,0,1e2,0,0,0,,\n");
  const std::vector<Demonstration> demos = MakeDemoCsvReader({.path = dir / "d.csv"})->Load();
  REQUIRE(demos.size() == 2);
  CHECK(demos[0].times(1) == 0.5);
  CHECK(demos[0].positions(0, 0) == 1.0);
  CHECK(demos[0].positions(1, 0) == 1.5);
  REQUIRE(demos[0].velocities.has_value());
  CHECK((*demos[0].velocities)(1, 0) == 1e-3);
  CHECK((*demos[0].velocities)(1, 1) == -2.0);
  CHECK(demos[1].positions(1, 2) == 100.0);
}

TEST_CASE("demo CSV reader refuses a control byte even in an ignored column",
          "[adapters][files][demo_csv]") {
  TempDir dir;
  // Before the byte check the extra column was only counted, never read, so
  // a file damaged there (NULs from a crash, a binary tail) loaded as if sound.
  const std::string text = std::string("demo,t,x,y,z,note\n0,0,1,2,3,ok\n0,1,1,2,4,\0\0\0\n", 45);
  WriteText(dir / "d.csv", text);
  CHECK_THROWS_MATCHES(MakeDemoCsvReader({.path = dir / "d.csv"})->Load(), FileFormatError,
                       Catch::Matchers::Message((dir / "d.csv").string() +
                                                ": byte offset 41 (line 3, column 11): control "
                                                "byte 0x00 (NUL) cannot appear in a text file; "
                                                "the file is damaged"));
  WriteText(dir / "d.csv", "demo,t,x,y,z,note\n0,0,1,2,3,ok\n0,1,1,2,4,\x7f\tfine\n");
  CHECK(MakeDemoCsvReader({.path = dir / "d.csv"})->Load().size() == 1);
}

struct Malformed {
  const char* what;
  const char* text;
  const char* message;  // exact what() after "<path>: "
};

TEST_CASE("demo CSV reader names file, line and column of every problem",
          "[adapters][files][demo_csv]") {
  const Malformed cases[] = {
      {"empty file", "", "line 1: the file is empty; expected the header demo,t,x,y,z"},
      {"blank file", "\n  \n", "line 1: the file is empty; expected the header demo,t,x,y,z"},
      {"wrong column name", "demo,time,x,y,z\n0,0,0,0,0\n",
       "line 1, column 2: expected column 't', got 'time' (the header must begin demo,t,x,y,z)"},
      {"short header", "demo,t,x\n",
       "line 1, column 4: missing column 'y' (the header must begin demo,t,x,y,z)"},
      {"incomplete velocities", "demo,t,x,y,z,vx,wrench\n",
       "line 1, column 7: expected column 'vy' (velocity columns come as vx,vy,vz directly "
       "after z)"},
      {"misplaced velocities", "demo,t,x,y,z,fx,vx,vy,vz\n",
       "line 1, column 7: column 'vx' is out of place (velocity columns come as vx,vy,vz "
       "directly after z)"},
      {"no data", "demo,t,x,y,z\n", "line 2: no data rows after the header"},
      {"not a number", "demo,t,x,y,z\n0,0,1,2,3\n0,1,abc,2,3\n",
       "line 3, column 3 (x): \"abc\" is not a finite number"},
      {"nan", "demo,t,x,y,z\n0,0,1,2,3\n0,1,1,nan,3\n",
       "line 3, column 4 (y): \"nan\" is not a finite number"},
      {"inf", "demo,t,x,y,z\n0,0,1,2,inf\n", "line 2, column 5 (z): \"inf\" is not a finite number"},
      {"overflow", "demo,t,x,y,z\n0,1e400,1,2,3\n",
       "line 2, column 2 (t): \"1e400\" is not a finite number"},
      {"bad velocity", "demo,t,x,y,z,vx,vy,vz\n0,0,1,2,3,0,0,0\n0,1,1,2,3,0,1..2,0\n",
       "line 3, column 7 (vy): \"1..2\" is not a finite number"},
      {"empty field", "demo,t,x,y,z\n0,0,,2,3\n", "line 2, column 3 (x): empty field; expected a number"},
      {"missing field", "demo,t,x,y,z,fx\n0,0,1,2,3,0\n0,1,1,2\n",
       "line 3, column 5 (z): missing field; the row has 4 fields, the header 6"},
      {"extra field", "demo,t,x,y,z\n0,0,1,2,3,4\n",
       "line 2, column 6: unexpected extra field; the header has 5 columns"},
      {"demo id not an integer", "demo,t,x,y,z\n0.5,0,1,2,3\n",
       "line 2, column 1 (demo): \"0.5\" is not an integer demo id"},
      {"time not increasing", "demo,t,x,y,z\n4,0,1,2,3\n4,0.5,1,2,3\n4,0.5,1,2,3\n",
       "line 4, column 2 (t): time 0.5 is not after the previous sample's 0.5 (line 3) in demo 4"},
      {"one-sample demo", "demo,t,x,y,z\n0,0,1,2,3\n0,1,1,2,3\n1,0,1,2,3\n2,0,1,2,3\n2,1,1,2,3\n",
       "line 4, column 1 (demo): demo 1 has only 1 sample; at least 2 are needed to estimate "
       "velocities"},
      {"one-sample last demo", "demo,t,x,y,z\n0,0,1,2,3\n0,1,1,2,3\n1,0,1,2,3\n",
       "line 4, column 1 (demo): demo 1 has only 1 sample; at least 2 are needed to estimate "
       "velocities"},
      {"demo reappears", "demo,t,x,y,z\n0,0,1,2,3\n0,1,1,2,3\n1,0,1,2,3\n1,1,1,2,3\n0,2,1,2,3\n",
       "line 6, column 1 (demo): demo 0 appears again after its rows ended at line 3; the rows "
       "of one demo must be contiguous"},
      {"blank lines still count", "demo,t,x,y,z\n\n\n0,0,1,2,3\n\n0,1,1,2,x\n",
       "line 6, column 5 (z): \"x\" is not a finite number"},
  };
  TempDir dir;
  for (const Malformed& c : cases) {
    INFO(c.what);
    const std::filesystem::path path = dir / "demos.csv";
    WriteText(path, c.text);
    const auto reader = MakeDemoCsvReader({.path = path});
    CHECK_THROWS_MATCHES(reader->Load(), FileFormatError,
                         Catch::Matchers::Message(path.string() + ": " + c.message));
  }
}

TEST_CASE("demo CSV reader reports files it cannot open", "[adapters][files][demo_csv]") {
  TempDir dir;
  const std::filesystem::path missing = dir / "missing.csv";
  CHECK_THROWS_MATCHES(MakeDemoCsvReader({.path = missing})->Load(), FileAccessError,
                       Catch::Matchers::Message(missing.string() +
                                                ": cannot open for reading: No such file or "
                                                "directory"));
  CHECK_THROWS_MATCHES(MakeDemoCsvReader({.path = dir.path()})->Load(), FileAccessError,
                       Catch::Matchers::Message(dir.path().string() +
                                                ": cannot read: it is a directory"));
}

TEST_CASE("demo CSV writer rejects what it cannot represent", "[adapters][files][demo_csv]") {
  TempDir dir;
  const auto writer = MakeDemoCsvWriter({.path = dir / "demos.csv"});
  std::vector<Demonstration> demos = AwkwardDemos(false);
  SECTION("2-D positions") {
    demos = {Demonstration{Eigen::VectorXd::LinSpaced(3, 0, 1), Eigen::MatrixXd::Zero(3, 2), {}}};
    CHECK_THROWS_MATCHES(writer->Save(demos), InvalidArgument,
                         MessageContains("3-D positions (x, y, z); got 2 columns"));
  }
  SECTION("a NaN") {
    demos[1].positions(2, 1) = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_MATCHES(writer->Save(demos), InvalidArgument,
                         MessageContains("demonstration 1 sample 2 has a non-finite position"));
  }
  CHECK(dir.Entries().empty());
}

TEST_CASE("demo CSV writer fails cleanly where it cannot write", "[adapters][files][demo_csv]") {
  TempDir dir;
  WriteText(dir / "a-file", "x");
  const std::filesystem::path impossible = dir / "a-file" / "demos.csv";
  CHECK_THROWS_MATCHES(MakeDemoCsvWriter({.path = impossible})->Save(AwkwardDemos(false)),
                       FileAccessError,
                       MessageContains(impossible.string() + ": cannot write: creating a "
                                                             "temporary file in"));
  CHECK_THROWS_MATCHES(MakeDemoCsvWriter({.path = impossible})->Save(AwkwardDemos(false)),
                       FileAccessError, MessageContains("Not a directory"));
  CHECK(dir.Entries() == std::vector<std::string>{"a-file"});
}

}  // namespace
}  // namespace boptgmm
