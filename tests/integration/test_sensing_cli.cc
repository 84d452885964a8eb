// Runs the real bopt-gmm binary with the AprilTag success sensor: evaluate
// and optimize judged by the sensor on frames rendered from the simulated
// scenes (--sensor apriltag-sim), sense on a folder of frames, and the
// command-line errors of the sensor flags and tools.

#include <sqlite3.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include "adapters/temp_dir.h"
#include "adapters/vision/drawn_chessboard.h"
#include "adapters/vision/drawn_tags.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "integration/run_cli.h"

namespace boptgmm {
namespace {

using testing::CheckFails;
using testing::ReadText;
using testing::TempDir;
using Outcome = testing::CliOutcome;

Outcome Run(const TempDir& dir, const std::string& args) { return testing::RunCli(dir, args); }

// A base policy of `task`: its default demonstrations, K = 5.
void FitBase(const TempDir& dir, const std::string& task) {
  const std::string seed = task == "drawer" ? "1" : "2";
  REQUIRE(Run(dir, "demos --task " + task + " --count 10 --seed " + seed + " --out " + task +
                       ".csv").exit_code == 0);
  REQUIRE(Run(dir, "fit --demos " + task + ".csv --components 5 --out " + task + ".json")
              .exit_code == 0);
}

// One column of one row of a query on a database, as text ("NULL" for null).
std::vector<std::string> Column(const std::string& db, const std::string& query) {
  sqlite3* connection = nullptr;
  std::vector<std::string> values;
  REQUIRE(sqlite3_open_v2(db.c_str(), &connection, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK);
  sqlite3_stmt* statement = nullptr;
  REQUIRE(sqlite3_prepare_v2(connection, query.c_str(), -1, &statement, nullptr) == SQLITE_OK);
  while (sqlite3_step(statement) == SQLITE_ROW) {
    const unsigned char* text = sqlite3_column_text(statement, 0);
    values.push_back(text == nullptr ? "NULL" : reinterpret_cast<const char*>(text));
  }
  sqlite3_finalize(statement);
  sqlite3_close(connection);
  return values;
}

}  // namespace

TEST_CASE("evaluate --sensor apriltag-sim agrees with the simulator's joint, on any thread count",
          "[integration][sensing]") {
  TempDir dir;
  FitBase(dir, "drawer");
  const std::string evaluate = "evaluate --task drawer --policy drawer.json --episodes 3 --seed 3 "
                               "--sensor apriltag-sim --format json";
  const Outcome one = Run(dir, evaluate + " --threads 1");
  const Outcome two = Run(dir, evaluate + " --threads 2");
  INFO("stderr: " << one.err << two.err);
  REQUIRE(one.exit_code == 0);
  REQUIRE(two.exit_code == 0);
  CHECK(one.out == two.out);
  const nlohmann::json result = nlohmann::json::parse(one.out);
  const nlohmann::json& sensor = result.at("sensor");
  CHECK(sensor.at("name") == "apriltag-sim");
  CHECK(sensor.at("unit") == "m");
  CHECK(sensor.at("judged") == result.at("episodes"));
  CHECK(result.at("episodes").get<int>() >= 2);
  CHECK(sensor.at("agree_with_joint") == sensor.at("judged"));
  CHECK(sensor.at("abs_error_max").get<double>() < 0.003);

  // Without the sensor, the same episodes end at the joint's threshold: the
  // verdicts are the simulator's own and agree with the sensor's.
  const Outcome plain = Run(dir, "evaluate --task drawer --policy drawer.json --episodes 3 --seed 3 "
                                 "--format json");
  REQUIRE(plain.exit_code == 0);
  CHECK(nlohmann::json::parse(plain.out).at("successes") == result.at("successes"));
  CHECK_FALSE(nlohmann::json::parse(plain.out).contains("sensor"));
}

TEST_CASE("evaluate --sensor apriltag-sim measures the hatch's slide and the door's hinge",
          "[integration][sensing]") {
  TempDir dir;
  for (const std::string task : {"hatch", "door"}) {
    FitBase(dir, task);
    const Outcome outcome = Run(dir, "evaluate --task " + task + " --policy " + task +
                                         ".json --episodes 2 --seed 5 --threads 2 --sensor "
                                         "apriltag-sim --format json");
    INFO(task << " stderr: " << outcome.err);
    REQUIRE(outcome.exit_code == 0);
    const nlohmann::json sensor = nlohmann::json::parse(outcome.out).at("sensor");
    CHECK(sensor.at("unit") == (task == "door" ? "rad" : "m"));
    CHECK(sensor.at("judged").get<int>() >= 1);
    CHECK(sensor.at("agree_with_joint") == sensor.at("judged"));
    // 2 mm on a slide; 0.5° on the hinge.
    CHECK(sensor.at("abs_error_max").get<double>() < (task == "door" ? 0.0087 : 0.002));
  }
}

TEST_CASE("evaluate lists every episode whose sensed verdict differs from the joint's",
          "[integration][sensing]") {
  TempDir dir;
  FitBase(dir, "hatch");
  // The hatch's scene tags, but a threshold of 0.10 m where the joint's is
  // 0.15 m: a sensed success stops the slide near 0.105 m, which the joint
  // counts as a failure.
  {
    std::ofstream config(dir / "low.json");
    config << R"({"static_tag": {"id": 0, "size": 0.08}, "moving_tag": {"id": 1, "size": 0.08},
                 "measure": "displacement", "axis": [1, 0, 0], "threshold": 0.10,
                 "window": 3, "sample_every_steps": 3, "detector": {"quad_decimate": 2}})";
  }
  const std::string evaluate = "evaluate --task hatch --policy hatch.json --episodes 4 --seed 5 --threads 2 "
                               "--sensor apriltag-sim --sensor-config low.json";
  const Outcome outcome = Run(dir, evaluate + " --format json");
  INFO("stderr: " << outcome.err);
  REQUIRE(outcome.exit_code == 0);
  const nlohmann::json sensor = nlohmann::json::parse(outcome.out).at("sensor");
  const nlohmann::json& disagreements = sensor.at("disagreements");
  REQUIRE(sensor.at("false_successes").get<int>() >= 1);
  CHECK(sensor.at("missed_successes") == 0);
  CHECK(disagreements.size() == sensor.at("false_successes").get<std::size_t>());
  CHECK(sensor.at("agree_with_joint").get<std::size_t>() + disagreements.size() ==
        sensor.at("judged").get<std::size_t>());
  int previous = -1;
  for (const nlohmann::json& d : disagreements) {
    INFO(d.dump());
    CHECK(d.at("index").get<int>() > previous);
    previous = d.at("index").get<int>();
    CHECK(d.at("sensor_success") == true);
    CHECK(d.at("measured_progress").get<double>() >= 0.10);
    CHECK(d.at("joint_progress").get<double>() < 0.15);
    // The sensor measured the slide the joint reports, to 2 mm.
    CHECK(d.at("measured_progress").get<double>() ==
          Approx(d.at("joint_progress").get<double>()).margin(0.002));
  }

  // The text report names each of them with its seed.
  const Outcome text = Run(dir, evaluate);
  REQUIRE(text.exit_code == 0);
  const nlohmann::json& first = disagreements.front();
  CHECK(text.out.find("  episode " + std::to_string(first.at("index").get<int>()) + " (seed " +
                      first.at("seed").get<std::string>() + "): the sensor says success at ") !=
        std::string::npos);
  CHECK(text.out.find("(threshold 0.15)") != std::string::npos);
}

TEST_CASE("optimize --sensor apriltag-sim stores every episode's measured progress",
          "[integration][sensing]") {
  TempDir dir;
  const Outcome run = Run(dir, "optimize --task hatch --episodes 8 --eval-episodes 4 "
                               "--deep-eval-episodes 2 --seed 2 --threads 2 --sensor apriltag-sim "
                               "--format json");
  INFO("stderr: " << run.err);
  REQUIRE(run.exit_code == 0);
  CHECK(nlohmann::json::parse(run.out).at("ending") == "finished");
  const std::string db = (dir / "runs.db").string();
  const std::vector<std::string> measured = Column(db, "SELECT measured_progress FROM episodes");
  REQUIRE(measured.size() >= 8 + 2);  // training, and the base's deep evaluation at least
  for (const std::string& value : measured) {
    INFO(value);
    CHECK(value != "NULL");
    CHECK(std::isfinite(std::stod(value)));
  }
  // The joint and the camera agree to millimetres on every episode.
  const std::vector<std::string> worst =
      Column(db, "SELECT max(abs(measured_progress - final_progress)) FROM episodes");
  REQUIRE(worst.size() == 1);
  CHECK(std::stod(worst[0]) < 0.003);
}

TEST_CASE("sense measures a folder of frames and saves annotated ones", "[integration][sensing]") {
  TempDir dir;
  // Ten frames of the drawn test scene, the moving tag 0, 1, … 9 cm along
  // the static tag's x axis.
  std::vector<double> displacements;
  for (int i = 0; i < 10; ++i) displacements.push_back(0.01 * i);
  testing::WriteFolder(dir / "frames", displacements);
  SaveCameraCalibration((dir / "camera.yaml").string(), testing::TestIntrinsics(), -1.0);
  {
    std::ofstream config(dir / "sensor.json");
    config << R"({"camera": {"uri": "images:frames"}, "calibration": "camera.yaml",
                 "static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06},
                 "measure": "displacement", "axis": [1, 0, 0], "threshold": 0.05})";
  }
  const Outcome sensed = Run(dir, "sense --sensor-config sensor.json --annotate shots "
                                  "--annotate-every 3 --format json");
  INFO("stderr: " << sensed.err);
  REQUIRE(sensed.exit_code == 0);
  std::istringstream lines(sensed.out);
  std::string line;
  std::vector<nlohmann::json> frames;
  nlohmann::json summary;
  while (std::getline(lines, line)) {
    const nlohmann::json value = nlohmann::json::parse(line);
    if (value.contains("summary")) {
      summary = value.at("summary");
    } else {
      frames.push_back(value);
    }
  }
  REQUIRE(frames.size() == 10);
  for (std::size_t i = 0; i < frames.size(); ++i) {
    INFO("frame " << i);
    REQUIRE(frames[i].at("valid") == true);
    CHECK(frames[i].at("progress").get<double>() == Approx(0.01 * static_cast<double>(i)).margin(0.002));
    CHECK(frames[i].at("tags").size() == 2);
  }
  CHECK(summary.at("frames") == 10);
  CHECK(summary.at("valid_frames") == 10);
  // Frames 0, 3, 6 and 9 were saved.
  for (const char* name : {"frame_000000.png", "frame_000003.png", "frame_000006.png",
                           "frame_000009.png"}) {
    INFO(name);
    CHECK(std::filesystem::file_size(dir / "shots" / name) > 1000);
  }
  CHECK_FALSE(std::filesystem::exists(dir / "shots" / "frame_000001.png"));
}

TEST_CASE("sense names a frame's size against the calibrated one, and makes no folder for a bad config",
          "[integration][sensing]") {
  TempDir dir;
  testing::WriteFolder(dir / "frames", {0.0, 0.01});
  CameraIntrinsics hd = testing::TestIntrinsics();
  hd.width = 1280;
  hd.height = 720;
  SaveCameraCalibration((dir / "hd.yaml").string(), hd, -1.0);
  {
    std::ofstream config(dir / "sensor.json");
    config << R"({"camera": {"uri": "images:frames"}, "calibration": "hd.yaml",
                 "static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06},
                 "measure": "displacement", "axis": [1, 0, 0], "threshold": 0.05})";
  }
  const Outcome text = Run(dir, "sense --sensor-config sensor.json");
  INFO("stdout: " << text.out << "stderr: " << text.err);
  CHECK(text.exit_code == 0);
  CHECK(text.out.find("INVALID wrong_frame_size (640x480, calibrated 1280x720)") != std::string::npos);
  CHECK(text.out.find("wrong_frame_size: 2 frames") != std::string::npos);
  const Outcome json = Run(dir, "sense --sensor-config sensor.json --format json --frames 1");
  REQUIRE(json.exit_code == 0);
  const nlohmann::json frame = nlohmann::json::parse(json.out.substr(0, json.out.find('\n')));
  CHECK(frame.at("problem") == "wrong_frame_size");
  CHECK(frame.at("width") == 640);
  CHECK(frame.at("height") == 480);

  // The configuration is read before --annotate's folder is made.
  {
    std::ofstream config(dir / "bad.json");
    config << R"({"camera": {"uri": "images:frames"}, "calibration": "hd.yaml", "window": 0})";
  }
  CheckFails(Run(dir, "sense --sensor-config bad.json --annotate shots"), 1, "sense", "bad.json");
  CHECK_FALSE(std::filesystem::exists(dir / "shots"));
}

TEST_CASE("evaluate names every aborted episode, and fails when the sensor judged none",
          "[integration][sensing]") {
  TempDir dir;
  FitBase(dir, "drawer");
  // The scene's tags, but no pose is plausible (the tags are more than 1 cm
  // apart): every episode is aborted at its start, none is a policy failure.
  {
    std::ofstream config(dir / "blind.json");
    config << R"({"static_tag": {"id": 0, "size": 0.064}, "moving_tag": {"id": 1, "size": 0.064},
                 "measure": "displacement", "axis": [0, 0, -1], "threshold": 0.18,
                 "max_tag_distance": 0.01})";
  }
  const Outcome blind = Run(dir, "evaluate --task drawer --policy drawer.json --episodes 2 --threads 1 "
                                 "--sensor apriltag-sim --sensor-config blind.json");
  CHECK(blind.exit_code == 1);
  CHECK(blind.err.find("episode 0 (seed ") != std::string::npos);
  CHECK(blind.err.find("episode 1 (seed ") != std::string::npos);
  CHECK(blind.err.find("implausible relative pose of moving tag 1 to static tag 0") != std::string::npos);
  CHECK(blind.err.find("at the start") != std::string::npos);
  CHECK(blind.err.find("all 2 episode(s) were aborted, none was judged") != std::string::npos);
  CHECK(blind.out.find("succeeded") == std::string::npos);

  // One camera sees one scene: more workers are refused before any episode.
  SaveCameraCalibration((dir / "camera.yaml").string(), testing::TestIntrinsics(), -1.0);
  testing::WriteFolder(dir / "frames", {0.0, 0.0, 0.0, 0.0, 0.0});
  {
    std::ofstream config(dir / "live.json");
    config << R"({"camera": {"uri": "images:frames"}, "calibration": "camera.yaml",
                 "static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06},
                 "measure": "displacement", "axis": [1, 0, 0], "threshold": 0.05})";
  }
  CheckFails(Run(dir, "evaluate --task drawer --policy drawer.json --episodes 2 --threads 2 "
                      "--sensor apriltag --sensor-config live.json"),
             2, "evaluate", "--threads must be 1");
  // The default (one worker per core) becomes one worker.
  const Outcome live = Run(dir, "evaluate --task drawer --policy drawer.json --episodes 1 "
                                "--sensor apriltag --sensor-config live.json --format json");
  INFO("stderr: " << live.err);
  REQUIRE(live.exit_code == 0);
  const nlohmann::json result = nlohmann::json::parse(live.out);
  CHECK(result.at("episodes").get<int>() + result.at("sensor").at("aborted").get<int>() == 1);
  CHECK(result.at("aborted_episodes").size() == static_cast<std::size_t>(result.at("sensor").at("aborted").get<int>()));
}

TEST_CASE("the sensor flags and tools refuse bad input with one clear line",
          "[integration][sensing]") {
  TempDir dir;
  FitBase(dir, "drawer");
  const std::string evaluate = "evaluate --task drawer --policy drawer.json --episodes 2 ";
  CheckFails(Run(dir, evaluate + "--sensor camera"), 2, "evaluate", "--sensor must be none");
  CheckFails(Run(dir, evaluate + "--sensor apriltag"), 2, "evaluate", "needs --sensor-config");
  CheckFails(Run(dir, evaluate + "--sensor-config x.json"), 2, "evaluate", "needs --sensor");
  CheckFails(Run(dir, evaluate + "--sensor apriltag-sim --sensor-pixel-noise -1"), 2, "evaluate",
             "--sensor-pixel-noise");
  CheckFails(Run(dir, evaluate + "--sensor-pixel-noise 7"), 2, "evaluate", "needs --sensor apriltag-sim");
  CheckFails(Run(dir, evaluate + "--sensor apriltag --sensor-config missing.json"), 1, "evaluate",
             "missing.json");
  CheckFails(Run(dir, "sense"), 2, "sense", "--sensor-config");
  // A file with apriltag-sim must describe the rendered scene's tags, measure and axis: other
  // sizes would scale every measurement into wrong verdicts, other ids blind every episode.
  const std::string drawer_tags = R"("static_tag": {"id": 0, "size": 0.064}, "moving_tag": {"id": 1, "size": 0.064})";
  const std::vector<std::pair<std::string, std::string>> mismatches = {
      {R"({"static_tag": {"id": 5, "size": 0.064}, "moving_tag": {"id": 1, "size": 0.064},
           "measure": "displacement", "axis": [0, 0, -1], "threshold": 0.18})",
       "static_tag.id is 5, but the drawer scene that --sensor apriltag-sim renders has 0"},
      {R"({"static_tag": {"id": 0, "size": 0.08}, "moving_tag": {"id": 1, "size": 0.064},
           "measure": "displacement", "axis": [0, 0, -1], "threshold": 0.18})",
       "static_tag.size is 0.08 m, but the drawer scene that --sensor apriltag-sim renders has 0.064 m"},
      {"{" + drawer_tags + R"(, "measure": "rotation", "axis": [0, 0, -1], "threshold": 0.3})",
       "measure is \"rotation\""},
      {"{" + drawer_tags + R"(, "measure": "displacement", "axis": [0, 0, 1], "threshold": 0.18})",
       "axis is (0, 0, 1)"},
  };
  for (std::size_t i = 0; i < mismatches.size(); ++i) {
    const std::string name = "mismatch" + std::to_string(i) + ".json";
    testing::WriteText(dir / name, mismatches[i].first);
    CheckFails(Run(dir, evaluate + "--sensor apriltag-sim --sensor-config " + name), 1, "evaluate",
               mismatches[i].second);
  }
  // A live sensor's file needs a camera; the error names the file.
  testing::WriteText(dir / "no_camera.json", "{" + drawer_tags +
                                                 R"(, "measure": "displacement", "axis": [0, 0, -1], "threshold": 0.18})");
  CheckFails(Run(dir, "sense --sensor-config no_camera.json"), 1, "sense", "'no_camera.json': no \"camera\"");
  CheckFails(Run(dir, evaluate + "--sensor apriltag --sensor-config no_camera.json --threads 1"), 1, "evaluate",
             "no_camera.json': no \"camera\"");
  // A camera that cannot be opened: an empty folder.
  std::filesystem::create_directories(dir / "empty");
  SaveCameraCalibration((dir / "camera.yaml").string(), testing::TestIntrinsics(), -1.0);
  {
    std::ofstream config(dir / "empty.json");
    config << R"({"camera": {"uri": "images:empty"}, "calibration": "camera.yaml",
                 "static_tag": {"id": 0, "size": 0.06}, "moving_tag": {"id": 1, "size": 0.06},
                 "measure": "displacement", "axis": [1, 0, 0], "threshold": 0.05})";
  }
  const Outcome empty = Run(dir, "sense --sensor-config empty.json");
  CHECK(empty.exit_code == 1);
  CHECK(empty.err.find("empty") != std::string::npos);
  CheckFails(Run(dir, "calibrate-camera --images empty --output cam.yaml"), 1, "calibrate-camera",
             "empty");
  CheckFails(Run(dir, "calibrate-camera --images empty --output cam.yaml --board 9by6"), 2,
             "calibrate-camera", "--board");
  CHECK_FALSE(std::filesystem::exists(dir / "cam.yaml"));
}

TEST_CASE("calibrate-camera bounds --board and --square, guards --output and ends its report's lines",
          "[integration][sensing]") {
  TempDir dir;
  std::filesystem::create_directories(dir / "chess");
  testing::WriteChessboardViews(dir / "chess", ChessboardOptions{}, 7);
  const std::string calibrate = "calibrate-camera --images chess ";
  const std::string name = "calibrate-camera";
  // Counts that overflow an int or would allocate a huge board are usage errors naming the value.
  CheckFails(Run(dir, calibrate + "--output cam.yaml --board 99999999999x6"), 2, name, "'99999999999x6'");
  CheckFails(Run(dir, calibrate + "--output cam.yaml --board 100000x100000"), 2, name, "'100000x100000'");
  CheckFails(Run(dir, calibrate + "--output cam.yaml --board 101x6"), 2, name, "2 to 100");
  CheckFails(Run(dir, calibrate + "--output cam.yaml --board -9x6"), 2, name, "--board");
  CheckFails(Run(dir, calibrate + "--output cam.yaml --square 1e308"), 2, name, "--square");
  CheckFails(Run(dir, calibrate + "--output cam.yaml --square 0"), 2, name, "--square");
  CheckFails(Run(dir, calibrate + "--output cam.yaml --square 1.5"), 2, name, "<= 1");
  const Outcome help = Run(dir, "calibrate-camera --help");
  CHECK(help.exit_code == 0);
  CHECK(help.out.find("2 to 100") != std::string::npos);

  // An output that is one of the images, or would be read as one next time, is refused.
  const std::string view0 = ReadText(dir / "chess" / "view0.png");
  CheckFails(Run(dir, calibrate + "--output chess/view0.png"), 1, name, "--images");
  CHECK(ReadText(dir / "chess" / "view0.png") == view0);
  CheckFails(Run(dir, calibrate + "--output chess/new.png"), 1, name, "--images folder");
  CheckFails(Run(dir, calibrate + "--output ''"), 2, name, "--output");
  // Before any image is read: the folder below holds one that cannot be decoded.
  std::filesystem::create_directories(dir / "broken");
  testing::WriteText(dir / "broken" / "x.png", "not a PNG");
  CheckFails(Run(dir, "calibrate-camera --images broken --output nofolder/cam.yaml"), 1, name, "nofolder");
  CHECK_FALSE(std::filesystem::exists(dir / "cam.yaml"));

  // The report's lines end; "wrote" starts its own.
  const Outcome ok = Run(dir, calibrate + "--output cam.yaml");
  INFO(ok.err);
  CHECK(ok.exit_code == 0);
  CHECK(ok.out.find("over 7 images\nwrote cam.yaml\n") != std::string::npos);
  testing::WriteText(dir / "chess" / "zz_blank.pgm", "P5\n640 480\n255\n" + std::string(640 * 480, '\x80'));
  const Outcome with_rejected = Run(dir, calibrate + "--output cam.yaml");
  CHECK(with_rejected.exit_code == 0);
  CHECK(with_rejected.out.find("no chessboard found in 1: zz_blank.pgm\nwrote cam.yaml\n") != std::string::npos);
}

TEST_CASE("calibrate-camera refuses duplicate views and names an image over OpenCV's pixel limit, in one line",
          "[integration][sensing]") {
  TempDir dir;
  const std::string name = "calibrate-camera";
  std::filesystem::create_directories(dir / "same");
  testing::WriteChessboardViews(dir / "same", ChessboardOptions{}, 1);
  for (int i = 1; i < 6; ++i) {
    std::filesystem::copy_file(dir / "same" / "view0.png", dir / "same" / ("view0_" + std::to_string(i) + ".png"));
  }
  CheckFails(Run(dir, "calibrate-camera --images same --output cam.yaml"), 1, name, "1 distinct views");
  std::filesystem::create_directories(dir / "bomb");
  testing::WritePngHeaderOnly(dir / "bomb" / "a_bomb.png", 60000, 60000);
  CheckFails(Run(dir, "calibrate-camera --images bomb --output cam.yaml"), 1, name, "a_bomb.png");
  CHECK_FALSE(std::filesystem::exists(dir / "cam.yaml"));
}

}  // namespace boptgmm
