// The sensor configuration file (JSON; docs/sensing.md, "Configuration
// file"). Every key is known: a typo is an error, not a silent default.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <set>
#include <sstream>
#include <string>
#include <system_error>
#include <vector>

#include <nlohmann/json.hpp>

#include "apriltag_sensor_internal.h"
#include "boptgmm/adapters/vision/apriltag_sensor.h"

namespace boptgmm {
namespace {

using Json = nlohmann::json;

// Reads one JSON object of the file, naming the file and the field's path
// ("camera.fps", "axis[1]") in every error.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const std::string& field, const std::string& why) const {
    throw SensorConfigError("sensor config '" + file_ + "': " + (field.empty() ? "" : field + ": ") + why);
  }

  void CheckKeys(const Json& object, const std::string& where, std::initializer_list<const char*> known) const {
    if (!object.is_object()) Fail(where, "must be a JSON object");
    for (const auto& [key, value] : object.items()) {
      bool found = false;
      for (const char* name : known) found = found || key == name;
      if (!found) {
        std::string list;
        for (const char* name : known) list += (list.empty() ? "" : ", ") + std::string(name);
        Fail(Join(where, key), "unknown key (known: " + list + ")");
      }
    }
  }

  static std::string Join(const std::string& where, const std::string& key) {
    return where.empty() ? key : where + "." + key;
  }

  double Number(const Json& value, const std::string& field) const {
    if (!value.is_number()) Fail(field, "must be a number, got " + value.dump());
    const double number = value.get<double>();
    if (!std::isfinite(number)) Fail(field, "must be finite");
    return number;
  }

  int Integer(const Json& value, const std::string& field) const {
    if (!value.is_number_integer()) Fail(field, "must be an integer, got " + value.dump());
    if (value.is_number_unsigned() && value.get<std::uint64_t>() > 2147483647u) {
      Fail(field, "is out of range: " + value.dump());
    }
    const auto number = value.get<std::int64_t>();
    if (number < -2147483647 || number > 2147483647) Fail(field, "is out of range: " + value.dump());
    return static_cast<int>(number);
  }

  std::string String(const Json& value, const std::string& field) const {
    if (!value.is_string()) Fail(field, "must be a string, got " + value.dump());
    return value.get<std::string>();
  }

  bool Boolean(const Json& value, const std::string& field) const {
    if (!value.is_boolean()) Fail(field, "must be true or false, got " + value.dump());
    return value.get<bool>();
  }

  // Calls read(value, path) when `key` is present.
  template <typename Read>
  void Optional(const Json& object, const std::string& where, const char* key, Read read) const {
    const auto it = object.find(key);
    if (it != object.end()) read(*it, Join(where, key));
  }

  template <typename Read>
  void Required(const Json& object, const std::string& where, const char* key, Read read) const {
    const auto it = object.find(key);
    if (it == object.end()) Fail(Join(where, key), "is missing");
    read(*it, Join(where, key));
  }

  TagSpec Tag(const Json& value, const std::string& field) const {
    CheckKeys(value, field, {"id", "size"});
    TagSpec tag;
    Required(value, field, "id", [&](const Json& v, const std::string& f) { tag.id = Integer(v, f); });
    Required(value, field, "size", [&](const Json& v, const std::string& f) { tag.size = Number(v, f); });
    if (tag.id < 0 || tag.id >= 587) Fail(Join(field, "id"), "must be a tag36h11 id (0 to 586), got " + std::to_string(tag.id));
    if (!(tag.size > 0.0)) Fail(Join(field, "size"), "must be > 0 m (the black square's edge)");
    return tag;
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

}  // namespace

namespace vision {

bool IsValidApartFromIntrinsics(const AprilTagSensorConfig& config, std::string* error) {
  AprilTagSensorConfig checked = config;
  checked.intrinsics = CameraIntrinsics{.width = 640, .height = 480, .fx = 500.0, .fy = 500.0, .cx = 320.0,
                                        .cy = 240.0, .distortion = {}};
  return checked.IsValid(error);
}

}  // namespace vision

AprilTagSensorConfig LoadSensorConfig(const std::string& path) {
  const Reader reader(path);
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw SensorConfigError("sensor config '" + path + "' does not exist or is not a file");
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  Json root;
  // A key given twice in one object is a mistake nlohmann would resolve
  // silently (the last one wins): refuse it, naming the key.
  std::vector<std::set<std::string>> keys_seen;
  std::string duplicate;
  const Json::parser_callback_t check_duplicates = [&](int /*depth*/, Json::parse_event_t event,
                                                       Json& parsed) {
    if (event == Json::parse_event_t::object_start) {
      keys_seen.emplace_back();
    } else if (event == Json::parse_event_t::object_end && !keys_seen.empty()) {
      keys_seen.pop_back();
    } else if (event == Json::parse_event_t::key && !keys_seen.empty() && duplicate.empty() &&
               !keys_seen.back().insert(parsed.get<std::string>()).second) {
      duplicate = parsed.get<std::string>();
    }
    return true;
  };
  try {
    root = Json::parse(text.str(), check_duplicates);
  } catch (const Json::exception& e) {
    // Syntax errors, and numbers JSON can hold but a double cannot (1e999).
    reader.Fail("", std::string("is not valid JSON: ") + e.what());
  }
  if (!duplicate.empty()) reader.Fail(duplicate, "is given more than once");
  reader.CheckKeys(root, "",
                   {"camera", "calibration", "static_tag", "moving_tag", "measure", "axis", "threshold", "window",
                    "grace_seconds", "stop_margin", "sample_every_steps", "max_frame_age_seconds", "pose_method", "detector",
                    "max_tag_distance", "max_reprojection_error", "detection_threads"});

  AprilTagSensorConfig config;
  reader.Optional(root, "", "camera", [&](const Json& camera, const std::string& where) {
    reader.CheckKeys(camera, where, {"uri", "width", "height", "fps", "fourcc", "images_fps", "paced"});
    CameraSourceConfig& c = config.camera;
    reader.Required(camera, where, "uri", [&](const Json& v, const std::string& f) { c.uri = reader.String(v, f); });
    reader.Optional(camera, where, "width", [&](const Json& v, const std::string& f) { c.width = reader.Integer(v, f); });
    reader.Optional(camera, where, "height", [&](const Json& v, const std::string& f) { c.height = reader.Integer(v, f); });
    reader.Optional(camera, where, "fps", [&](const Json& v, const std::string& f) { c.fps = reader.Number(v, f); });
    reader.Optional(camera, where, "fourcc", [&](const Json& v, const std::string& f) { c.fourcc = reader.String(v, f); });
    reader.Optional(camera, where, "images_fps",
                    [&](const Json& v, const std::string& f) { c.images_fps = reader.Number(v, f); });
    reader.Optional(camera, where, "paced", [&](const Json& v, const std::string& f) { c.paced = reader.Boolean(v, f); });
    // The struct's own check names the field ("camera.fps ...").
    std::string why;
    if (!c.IsValid(&why)) reader.Fail("", why);
    // A recording's path, like the calibration's, is relative to the config
    // file's folder: the file means the same from any working directory.
    for (const std::string scheme : {"video:", "images:"}) {
      if (c.uri.compare(0, scheme.size(), scheme) != 0) continue;
      const std::filesystem::path file = c.uri.substr(scheme.size());
      if (file.is_relative()) c.uri = scheme + (std::filesystem::path(path).parent_path() / file).string();
    }
  });
  bool calibrated = false;
  reader.Optional(root, "", "calibration", [&](const Json& v, const std::string& f) {
    std::filesystem::path calibration = reader.String(v, f);
    if (calibration.empty()) reader.Fail(f, "is empty");
    if (calibration.is_relative()) calibration = std::filesystem::path(path).parent_path() / calibration;
    // The calibration's own errors name its file and field.
    config.intrinsics = LoadCameraCalibration(calibration.string());
    calibrated = true;
  });
  if (!config.camera.uri.empty() && !calibrated) {
    reader.Fail("calibration", "is missing: a camera (camera.uri) needs its calibration file");
  }
  reader.Required(root, "", "static_tag", [&](const Json& v, const std::string& f) { config.static_tag = reader.Tag(v, f); });
  reader.Required(root, "", "moving_tag", [&](const Json& v, const std::string& f) { config.moving_tag = reader.Tag(v, f); });
  if (config.static_tag.id == config.moving_tag.id) {
    reader.Fail("moving_tag.id", "must differ from static_tag.id (both are " + std::to_string(config.static_tag.id) + ")");
  }
  reader.Required(root, "", "measure", [&](const Json& v, const std::string& f) {
    const std::string measure = reader.String(v, f);
    if (measure == "displacement") {
      config.measure = ProgressMeasure::kDisplacement;
    } else if (measure == "rotation") {
      config.measure = ProgressMeasure::kRotation;
    } else {
      reader.Fail(f, "must be \"displacement\" or \"rotation\", got \"" + measure + "\"");
    }
  });
  reader.Required(root, "", "axis", [&](const Json& v, const std::string& f) {
    if (!v.is_array() || v.size() != 3) reader.Fail(f, "must be an array of 3 numbers, got " + v.dump());
    Eigen::Vector3d axis;
    for (int i = 0; i < 3; ++i) axis[i] = reader.Number(v[static_cast<std::size_t>(i)], f + "[" + std::to_string(i) + "]");
    const double norm = axis.norm();
    if (!(norm > 1e-9)) reader.Fail(f, "must not be zero");
    config.axis = axis / norm;
  });
  reader.Required(root, "", "threshold",
                  [&](const Json& v, const std::string& f) { config.success_threshold = reader.Number(v, f); });
  // Unless given: 5 % of the threshold past it (9 mm on a 0.18 m drawer).
  config.stop_margin = 0.05 * std::abs(config.success_threshold);
  reader.Optional(root, "", "stop_margin",
                  [&](const Json& v, const std::string& f) { config.stop_margin = reader.Number(v, f); });
  reader.Optional(root, "", "window", [&](const Json& v, const std::string& f) { config.window = reader.Integer(v, f); });
  reader.Optional(root, "", "grace_seconds",
                  [&](const Json& v, const std::string& f) { config.grace_seconds = reader.Number(v, f); });
  reader.Optional(root, "", "sample_every_steps",
                  [&](const Json& v, const std::string& f) { config.sample_every_steps = reader.Integer(v, f); });
  reader.Optional(root, "", "max_frame_age_seconds",
                  [&](const Json& v, const std::string& f) { config.max_frame_age_seconds = reader.Number(v, f); });
  reader.Optional(root, "", "pose_method", [&](const Json& v, const std::string& f) {
    const std::string method = reader.String(v, f);
    if (method == "apriltag") {
      config.pose_method = PoseMethod::kAprilTag;
    } else if (method == "ippe") {
      config.pose_method = PoseMethod::kIppe;
    } else {
      reader.Fail(f, "must be \"apriltag\" or \"ippe\", got \"" + method + "\"");
    }
  });
  reader.Optional(root, "", "detector", [&](const Json& detector, const std::string& where) {
    reader.CheckKeys(detector, where,
                     {"quad_decimate", "quad_sigma", "refine_edges", "max_hamming", "min_decision_margin"});
    TagDetectorOptions& d = config.detector;
    reader.Optional(detector, where, "quad_decimate",
                    [&](const Json& v, const std::string& f) { d.quad_decimate = reader.Number(v, f); });
    reader.Optional(detector, where, "quad_sigma",
                    [&](const Json& v, const std::string& f) { d.quad_sigma = reader.Number(v, f); });
    reader.Optional(detector, where, "refine_edges",
                    [&](const Json& v, const std::string& f) { d.refine_edges = reader.Boolean(v, f); });
    reader.Optional(detector, where, "max_hamming",
                    [&](const Json& v, const std::string& f) { d.max_hamming = reader.Integer(v, f); });
    reader.Optional(detector, where, "min_decision_margin",
                    [&](const Json& v, const std::string& f) { d.min_decision_margin = reader.Number(v, f); });
    std::string why;
    if (!d.IsValid(&why)) reader.Fail("", why);
  });
  reader.Optional(root, "", "max_tag_distance",
                  [&](const Json& v, const std::string& f) { config.max_tag_distance = reader.Number(v, f); });
  reader.Optional(root, "", "max_reprojection_error",
                  [&](const Json& v, const std::string& f) { config.max_reprojection_error = reader.Number(v, f); });
  reader.Optional(root, "", "detection_threads",
                  [&](const Json& v, const std::string& f) { config.detection_threads = reader.Integer(v, f); });

  // A configuration for rendered frames has no calibration (the scene
  // camera brings its own intrinsics): the rest is still checked here, so
  // that its errors name the file.
  std::string why;
  const bool valid = calibrated ? config.IsValid(&why) : vision::IsValidApartFromIntrinsics(config, &why);
  if (!valid) reader.Fail("", why);
  return config;
}

}  // namespace boptgmm
