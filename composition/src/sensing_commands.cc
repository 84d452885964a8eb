// bopt-gmm sense and calibrate-camera: the tools a lab uses to set up the
// AprilTag success sensor's camera before a run (docs/sensing.md).

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "boptgmm/adapters/vision/apriltag_sensor.h"
#include "boptgmm/adapters/vision/sensor_tools.h"
#include "boptgmm/infrastructure/atomic_file.h"
#include "boptgmm/infrastructure/signals.h"
#include "cli.h"
#include "sensor_options.h"
#include "sensing_commands.h"

namespace boptgmm::cli {
namespace {

const CommandInfo kSenseInfo{
    .name = "sense",
    .synopsis = "--sensor-config FILE [--frames N] [--annotate DIR] [--annotate-every K] "
                "[--format text|json]",
    .summary =
        "Shows what the AprilTag success sensor sees, frame by frame: the tags found (id,\n"
        "decision margin, reprojection error), the moving tag's coordinate in the static tag's\n"
        "frame, the progress since the first valid frame, what is wrong when the frame cannot\n"
        "be measured, and the detection time. Ends after N frames, at the end of a recording\n"
        "or on Ctrl-C, with a summary: the share of valid frames, the spread of the progress\n"
        "(on a still scene, the sensor's noise) and the detection rate. --annotate saves\n"
        "frames with the tags' outlines, axes and the measurement drawn, for a person to look at.",
};

const CommandInfo kCalibrateInfo{
    .name = "calibrate-camera",
    .synopsis = "--images DIR --output FILE [--board 9x6] [--square M]",
    .summary =
        "Calibrates a camera's intrinsics and distortion (k1 k2 p1 p2 k3) from a folder of\n"
        "chessboard images and writes them as the YAML that OpenCV's calibration writes\n"
        "(camera_matrix, distortion_coefficients, image_width, image_height), which a sensor\n"
        "configuration names as its calibration. --board counts inner corners per row x per\n"
        "column (2 to 100 each); --square is a square's edge in metres (> 0, at most 1). Views\n"
        "whose corners lie within 1 px (mean) of an earlier view's are left out as duplicates;\n"
        "at least 5 distinct views must remain. --output must not be one of the images.",
};

// Reads --board COLUMNSxROWS: two decimal counts, each within
// ChessboardOptions' bounds, so no count overflows or allocates a huge board.
void ParseBoard(const std::string& text, ChessboardOptions* board) {
  const std::string usage = "--board must be COLUMNSxROWS of inner corners, each " +
                            std::to_string(ChessboardOptions::kMinInnerCorners) + " to " +
                            std::to_string(ChessboardOptions::kMaxInnerCorners) + ", e.g. 9x6, got '" + text + "'";
  const std::size_t x = text.find_first_of("xX");
  if (x == std::string::npos) throw UsageError(usage);
  const auto count = [&](const std::string& digits) {
    // Three digits hold every allowed count; more is out of range anyway.
    if (digits.empty() || digits.size() > 3 ||
        !std::all_of(digits.begin(), digits.end(), [](unsigned char c) { return std::isdigit(c) != 0; })) {
      throw UsageError(usage);
    }
    const int value = std::stoi(digits);
    if (value < ChessboardOptions::kMinInnerCorners || value > ChessboardOptions::kMaxInnerCorners) {
      throw UsageError(usage);
    }
    return value;
  };
  board->inner_columns = count(text.substr(0, x));
  board->inner_rows = count(text.substr(x + 1));
}

std::string FormatNumber(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

bool HasImageExtension(const std::filesystem::path& file) {
  std::string extension = file.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return extension == ".png" || extension == ".jpg" || extension == ".jpeg" || extension == ".pgm" ||
         extension == ".bmp";
}

// Refuses, before any image is read, an --output that is empty, lies in a
// folder that does not exist, is one of the files in the --images folder,
// or would be read as an image by the next calibration of that folder.
void CheckCalibrationOutput(const std::string& output, const std::string& images) {
  namespace fs = std::filesystem;
  if (output.empty()) throw UsageError("--output must name a file, got ''");
  std::error_code ec;
  const fs::path target(output);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (!fs::is_directory(folder, ec)) {
    throw FileWriteError(target, "cannot be the --output output: its folder '" + folder.string() +
                                     "' does not exist; create it or choose another file");
  }
  std::vector<ProtectedInput> inputs;
  if (fs::is_directory(images, ec)) {
    for (const fs::directory_entry& entry : fs::directory_iterator(images, ec)) {
      if (entry.is_regular_file(ec)) inputs.push_back({"--images", entry.path()});
    }
    if (HasImageExtension(target) && fs::equivalent(folder, images, ec) && !ec) {
      throw FileWriteError(target, "cannot be the --output output: it is in the --images folder (" + images +
                                       ") with an image's extension, so the next calibration would read it; "
                                       "choose another file");
    }
  }
  CheckOutputTarget("--output", target, inputs);
}

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double position = q * static_cast<double>(values.size() - 1);
  const auto below = static_cast<std::size_t>(std::floor(position));
  const std::size_t above = std::min(below + 1, values.size() - 1);
  const double fraction = position - static_cast<double>(below);
  return values[below] + fraction * (values[above] - values[below]);
}

std::string Fixed(double value, int digits) {
  if (!std::isfinite(value)) return "-";
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", digits, value);
  return text;
}

// One frame as a line for a person.
std::string FrameLine(const FrameReport& report, double progress, const std::string& unit,
                      bool have_reference, const CameraIntrinsics& calibrated) {
  std::ostringstream line;
  line << "frame " << report.sequence << "  t " << Fixed(report.time, 3) << " s  ";
  if (report.problem == SensingProblem::kNone) {
    line << "coordinate " << Fixed(report.coordinate, 4) << " " << unit;
    if (have_reference) line << "  progress " << (progress >= 0 ? "+" : "") << Fixed(progress, 4) << " " << unit;
  } else {
    line << "INVALID " << ToString(report.problem);
    if (report.problem == SensingProblem::kWrongFrameSize) {
      line << " (" << report.width << "x" << report.height << ", calibrated " << calibrated.width << "x"
           << calibrated.height << ")";
    }
  }
  line << "  tags";
  if (report.tags.empty()) line << " none";
  for (const TagSighting& tag : report.tags) {
    line << " " << tag.id << "(margin " << Fixed(tag.decision_margin, 0);
    if (tag.has_pose) {
      line << ", " << Fixed(tag.p_camera_tag.norm(), 3) << " m, err " << Fixed(tag.reprojection_error, 2)
           << " px";
    }
    line << ")";
  }
  line << "  " << Fixed(report.detection_ms, 1) << " ms";
  return line.str();
}

}  // namespace

int RunSense(int argc, char** argv) {
  return RunGuarded(kSenseInfo.name, [&] {
    po::options_description options("Options");
    options.add_options()
        ("sensor-config", po::value<std::string>()->value_name("FILE"),
         "sensor configuration JSON (docs/sensing.md)")
        ("frames", po::value<int>()->value_name("N")->default_value(0),
         "stop after N frames (0: at the end of a recording, or on Ctrl-C)")
        ("annotate", po::value<std::string>()->value_name("DIR"),
         "save annotated frames (frame_NNNNNN.png) into this folder")
        ("annotate-every", po::value<int>()->value_name("K")->default_value(1),
         "with --annotate: save every K-th frame")
        ("format", po::value<std::string>()->value_name("FMT")->default_value("text"),
         "text (a line per frame and a summary) or json (one object per frame, then a summary)");
    const Invocation in = Parse(kSenseInfo, options, argc, argv);
    if (in.help_printed) return kExitSuccess;
    if (!in.values.count("sensor-config")) throw UsageError("--sensor-config FILE is required");
    const int max_frames = Get<int>(in, "frames");
    if (max_frames < 0 || max_frames > 100000000) {
      throw UsageError("--frames must be in [0, 1e8], got " + std::to_string(max_frames));
    }
    const int every = Get<int>(in, "annotate-every");
    if (every < 1 || every > 1000000) {
      throw UsageError("--annotate-every must be in [1, 1e6], got " + std::to_string(every));
    }
    const bool json = IsJsonFormat(Get<std::string>(in, "format"));
    // A bad configuration is said before any folder is made.
    const AprilTagSensorConfig config = LoadCameraSensorConfig(Get<std::string>(in, "sensor-config"));
    std::string annotate;
    if (in.values.count("annotate")) {
      annotate = Get<std::string>(in, "annotate");
      std::error_code error;
      std::filesystem::create_directories(annotate, error);
      if (error || !std::filesystem::is_directory(annotate)) {
        throw UsageError("--annotate " + annotate + ": not a folder that can be made (" +
                         error.message() + ")");
      }
    }
    const std::string unit = config.progress_unit();
    SignalStopRequest signals;
    SensorMonitor monitor(config);
    if (!json) std::cout << "sensing " << monitor.DescribeSource() << "\n";

    FrameReport report;
    int frames = 0;
    bool have_reference = false;
    FrameReport reference;
    std::vector<double> progress_values, detection_ms;
    std::map<std::string, int> problems;
    double first_time = 0.0, last_time = 0.0;
    while ((max_frames == 0 || frames < max_frames) && !signals.requested() && monitor.Next(&report)) {
      if (frames == 0) first_time = report.time;
      last_time = report.time;
      ++frames;
      detection_ms.push_back(report.detection_ms);
      const bool valid = report.problem == SensingProblem::kNone;
      if (valid && !have_reference) {
        have_reference = true;
        reference = report;
      }
      // The sensor's own difference: a rotation across ±π stays small.
      const double progress = valid ? monitor.Progress(reference, report) : std::nan("");
      if (valid) progress_values.push_back(progress);
      ++problems[std::string(ToString(report.problem))];
      if (json) {
        JsonOut out;
        out.BeginObject()
            .Key("frame").Integer(report.sequence)
            .Key("time").Number(report.time)
            .Key("valid").Bool(valid)
            .Key("problem").String(ToString(report.problem))
            .Key("width").Integer(report.width)
            .Key("height").Integer(report.height);
        if (valid) out.Key("coordinate").Number(report.coordinate).Key("progress").Number(progress);
        out.Key("detection_ms").Number(report.detection_ms).Key("tags").BeginArray();
        for (const TagSighting& tag : report.tags) {
          out.BeginObject().Key("id").Integer(tag.id).Key("decision_margin").Number(tag.decision_margin);
          if (tag.has_pose) {
            out.Key("distance").Number(tag.p_camera_tag.norm())
                .Key("reprojection_error").Number(tag.reprojection_error);
          }
          out.EndObject();
        }
        out.EndArray().EndObject();
        std::cout << out.str() << "\n";
      } else {
        std::cout << FrameLine(report, progress, unit, have_reference, config.intrinsics) << "\n";
      }
      if (!annotate.empty() && (frames - 1) % every == 0) {
        char name[64];
        std::snprintf(name, sizeof name, "frame_%06lld.png", static_cast<long long>(report.sequence));
        monitor.SaveAnnotated((std::filesystem::path(annotate) / name).string(),
                              have_reference ? &reference : nullptr);
      }
    }

    const int valid_frames = static_cast<int>(progress_values.size());
    const double span = last_time - first_time;
    if (json) {
      JsonOut out;
      out.BeginObject()
          .Key("summary").BeginObject()
          .Key("frames").Integer(frames)
          .Key("valid_frames").Integer(valid_frames)
          .Key("problems").BeginObject();
      for (const auto& [name, n] : problems) out.Key(name).Integer(n);
      out.EndObject()
          .Key("progress_median").Number(Quantile(progress_values, 0.5))
          .Key("progress_min").Number(Quantile(progress_values, 0.0))
          .Key("progress_max").Number(Quantile(progress_values, 1.0))
          .Key("detection_ms_median").Number(Quantile(detection_ms, 0.5))
          .Key("detection_ms_p95").Number(Quantile(detection_ms, 0.95))
          .EndObject().EndObject();
      std::cout << out.str() << "\n";
    } else {
      std::cout << "\n" << frames << " frames, " << valid_frames << " valid ("
                << Fixed(frames > 0 ? 100.0 * valid_frames / frames : 0.0, 1) << " %)";
      if (frames > 1 && span > 0) std::cout << " over " << Fixed(span, 2) << " s of source time";
      std::cout << "\n";
      for (const auto& [name, n] : problems) {
        if (name != "none") std::cout << "  " << name << ": " << n << " frames\n";
      }
      if (valid_frames > 0) {
        std::cout << "progress since the first valid frame: median " << Fixed(Quantile(progress_values, 0.5), 4)
                  << ", min " << Fixed(Quantile(progress_values, 0.0), 4) << ", max "
                  << Fixed(Quantile(progress_values, 1.0), 4) << " " << unit
                  << " (on a still scene: the sensor's noise)\n";
      }
      if (frames > 0) {
        std::cout << "detection: median " << Fixed(Quantile(detection_ms, 0.5), 1) << " ms, 95 % "
                  << Fixed(Quantile(detection_ms, 0.95), 1) << " ms per frame on one thread\n";
      }
    }
    if (frames == 0) {
      throw ExternalError("the camera delivered no frame (" + monitor.DescribeSource() + ")");
    }
    return signals.requested() ? 128 + signals.signal() : kExitSuccess;
  });
}

int RunCalibrateCamera(int argc, char** argv) {
  return RunGuarded(kCalibrateInfo.name, [&] {
    po::options_description options("Options");
    options.add_options()
        ("images", po::value<std::string>()->value_name("DIR"), "folder of chessboard images")
        ("output", po::value<std::string>()->value_name("FILE"), "calibration YAML to write")
        ("board", po::value<std::string>()->value_name("CxR")->default_value("9x6"),
         "inner corners per row x per column, 2 to 100 each")
        ("square", po::value<double>()->value_name("M")->default_value(0.025, "0.025"),
         "edge of one square (m), > 0 and <= 1");
    const Invocation in = Parse(kCalibrateInfo, options, argc, argv);
    if (in.help_printed) return kExitSuccess;
    if (!in.values.count("images")) throw UsageError("--images DIR is required");
    if (!in.values.count("output")) throw UsageError("--output FILE is required");
    ChessboardOptions board;
    ParseBoard(Get<std::string>(in, "board"), &board);
    board.square_size = Get<double>(in, "square");
    if (!(board.square_size > 0.0) || !(board.square_size <= ChessboardOptions::kMaxSquareSize)) {
      throw UsageError("--square must be a square's edge in metres, > 0 and <= " +
                       FormatNumber(ChessboardOptions::kMaxSquareSize) + ", got " + FormatNumber(board.square_size));
    }
    std::string why;
    if (!board.IsValid(&why)) throw UsageError("--board/--square: " + why);
    const std::string images = Get<std::string>(in, "images");
    const std::string output = Get<std::string>(in, "output");
    // The YAML is written after every image is read: refuse a bad target first.
    CheckCalibrationOutput(output, images);
    const CalibrationResult result = CalibrateCamera(images, board);
    SaveCameraCalibration(output, result.intrinsics, result.rms_reprojection_error);
    std::cout << result.Report() << "wrote " << output << "\n";
    return kExitSuccess;
  });
}

}  // namespace boptgmm::cli
