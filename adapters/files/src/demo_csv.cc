#include "boptgmm/adapters/files/demo_csv.h"

#include <charconv>
#include <cmath>
#include <map>
#include <sstream>
#include <utility>

#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/domain/errors.h"
#include "csv.h"
#include "text_file.h"

namespace boptgmm {
namespace {

using files_internal::CsvRow;
using files_internal::FailAt;

constexpr int kStateDim = 3;
// Fixed leading columns; velocities, when present, follow directly.
constexpr std::string_view kLeadingColumns[] = {"demo", "t", "x", "y", "z"};
constexpr std::string_view kVelocityColumns[] = {"vx", "vy", "vz"};
constexpr int kFirstVelocityColumn = 5;  // 0-based

// Samples of one demo as they are read, before they become Eigen matrices.
struct DemoRows {
  long long id = 0;
  int first_line = 0;
  int last_line = 0;
  std::vector<double> times;
  std::vector<double> positions;   // row-major, kStateDim per sample
  std::vector<double> velocities;  // row-major, kStateDim per sample, or empty
};

Demonstration ToDemonstration(const DemoRows& rows, bool has_velocities) {
  const Eigen::Index n = static_cast<Eigen::Index>(rows.times.size());
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, kStateDim, Eigen::RowMajor>;
  Demonstration demo;
  demo.times = Eigen::Map<const Eigen::VectorXd>(rows.times.data(), n);
  demo.positions = Eigen::Map<const RowMajor>(rows.positions.data(), n, kStateDim);
  if (has_velocities) {
    demo.velocities = Eigen::MatrixXd(Eigen::Map<const RowMajor>(rows.velocities.data(), n,
                                                                 kStateDim));
  }
  return demo;
}

// Returns whether the header declares velocities; throws on a bad header.
bool CheckHeader(const CsvRow& header, const std::filesystem::path& path) {
  const std::string expected = "the header must begin demo,t,x,y,z";
  for (int c = 0; c < 5; ++c) {
    if (c >= static_cast<int>(header.fields.size())) {
      FailAt(path, header.line, c + 1, "",
             "missing column '" + std::string(kLeadingColumns[c]) + "' (" + expected + ")");
    }
    if (header.fields[c] != kLeadingColumns[c]) {
      FailAt(path, header.line, c + 1, "",
             "expected column '" + std::string(kLeadingColumns[c]) + "', got '" +
                 std::string(header.fields[c]) + "' (" + expected + ")");
    }
  }
  const bool has_velocities = header.fields.size() > kFirstVelocityColumn &&
                              header.fields[kFirstVelocityColumn] == kVelocityColumns[0];
  for (int i = 0; i < 3 && has_velocities; ++i) {
    const int c = kFirstVelocityColumn + i;
    if (c >= static_cast<int>(header.fields.size()) || header.fields[c] != kVelocityColumns[i]) {
      FailAt(path, header.line, c + 1, "",
             "expected column '" + std::string(kVelocityColumns[i]) +
                 "' (velocity columns come as vx,vy,vz directly after z)");
    }
  }
  // A velocity column elsewhere would silently be ignored; say so instead.
  const std::size_t extra_from = has_velocities ? kFirstVelocityColumn + 3 : kFirstVelocityColumn;
  for (std::size_t c = extra_from; c < header.fields.size(); ++c) {
    for (std::string_view v : kVelocityColumns) {
      if (header.fields[c] == v) {
        FailAt(path, header.line, static_cast<int>(c) + 1, "",
               "column '" + std::string(v) +
                   "' is out of place (velocity columns come as vx,vy,vz directly after z)");
      }
    }
  }
  for (std::size_t c = 0; c < header.fields.size(); ++c) {
    if (header.fields[c].empty()) {
      FailAt(path, header.line, static_cast<int>(c) + 1, "", "empty column name");
    }
  }
  return has_velocities;
}

long long ParseDemoId(std::string_view field, const std::filesystem::path& path, int line) {
  long long id = 0;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, id);
  if (field.empty() || ec != std::errc() || ptr != end) {
    FailAt(path, line, 1, "demo", files_internal::Quote(field) + " is not an integer demo id");
  }
  return id;
}

void CheckLength(const DemoRows& demo, const std::filesystem::path& path) {
  if (demo.times.size() < 2) {
    FailAt(path, demo.first_line, 1, "demo",
           "demo " + std::to_string(demo.id) +
               " has only 1 sample; at least 2 are needed to estimate velocities");
  }
}

class DemoCsvReader final : public DemoSource {
 public:
  explicit DemoCsvReader(DemoCsvReaderConfig config) : config_(std::move(config)) {}

 private:
  std::vector<Demonstration> DoLoad() override {
    const std::filesystem::path& path = config_.path;
    const std::string text = files_internal::ReadTextFile(path);
    files_internal::RequireTextBytes(text, path);
    const std::vector<CsvRow> rows = files_internal::SplitCsv(text);
    if (rows.empty()) {
      throw FileFormatError(path, "line 1: the file is empty; expected the header demo,t,x,y,z");
    }
    const CsvRow& header = rows.front();
    const bool has_velocities = CheckHeader(header, path);
    if (rows.size() == 1) {
      throw FileFormatError(path, "line " + std::to_string(header.line + 1) +
                                      ": no data rows after the header");
    }

    std::vector<DemoRows> demos;
    std::map<long long, int> last_line_of;  // demo id -> last line, to catch reappearance
    for (std::size_t r = 1; r < rows.size(); ++r) {
      const CsvRow& row = rows[r];
      files_internal::CheckFieldCount(row, header.fields, path);
      const long long id = ParseDemoId(row.fields[0], path, row.line);
      if (demos.empty() || demos.back().id != id) {
        if (const auto seen = last_line_of.find(id); seen != last_line_of.end()) {
          FailAt(path, row.line, 1, "demo",
                 "demo " + std::to_string(id) + " appears again after its rows ended at line " +
                     std::to_string(seen->second) + "; the rows of one demo must be contiguous");
        }
        if (!demos.empty()) CheckLength(demos.back(), path);
        DemoRows started;
        started.id = id;
        started.first_line = row.line;
        demos.push_back(std::move(started));
      }
      DemoRows& demo = demos.back();
      const double t = files_internal::ParseFiniteNumber(row.fields[1], path, row.line, 2, "t");
      if (!demo.times.empty() && !(t > demo.times.back())) {
        std::ostringstream detail;
        detail.precision(17);
        detail << "time " << t << " is not after the previous sample's " << demo.times.back()
               << " (line " << demo.last_line << ") in demo " << id;
        FailAt(path, row.line, 2, "t", detail.str());
      }
      demo.times.push_back(t);
      for (int i = 0; i < kStateDim; ++i) {
        const int c = 2 + i;
        demo.positions.push_back(files_internal::ParseFiniteNumber(
            row.fields[c], path, row.line, c + 1, kLeadingColumns[c]));
      }
      for (int i = 0; i < kStateDim && has_velocities; ++i) {
        const int c = kFirstVelocityColumn + i;
        demo.velocities.push_back(files_internal::ParseFiniteNumber(
            row.fields[c], path, row.line, c + 1, kVelocityColumns[i]));
      }
      demo.last_line = row.line;
      last_line_of[id] = row.line;
    }
    CheckLength(demos.back(), path);

    std::vector<Demonstration> result;
    result.reserve(demos.size());
    for (const DemoRows& demo : demos) result.push_back(ToDemonstration(demo, has_velocities));
    return result;
  }

  std::string DoDescribe() const override { return config_.path.string(); }

  DemoCsvReaderConfig config_;
};

class DemoCsvWriter final : public DemoSink {
 public:
  explicit DemoCsvWriter(DemoCsvWriterConfig config) : config_(std::move(config)) {}

 private:
  void DoSave(const std::vector<Demonstration>& demonstrations) override {
    if (demonstrations.front().positions.cols() != kStateDim) {
      throw InvalidArgument("demo CSV holds 3-D positions (x, y, z); got " +
                            std::to_string(demonstrations.front().positions.cols()) +
                            " columns for " + config_.path.string());
    }
    const bool has_velocities = demonstrations.front().velocities.has_value();
    std::string text = has_velocities ? "demo,t,x,y,z,vx,vy,vz\n" : "demo,t,x,y,z\n";
    for (std::size_t d = 0; d < demonstrations.size(); ++d) {
      const Demonstration& demo = demonstrations[d];
      const std::string id = std::to_string(d);
      for (Eigen::Index i = 0; i < demo.positions.rows(); ++i) {
        text += id;
        const auto append = [&](double value, const char* what) {
          if (!std::isfinite(value)) {
            throw InvalidArgument("demo CSV: demonstration " + id + " sample " +
                                  std::to_string(i) + " has a non-finite " + what);
          }
          text += ',';
          files_internal::AppendNumber(value, &text);
        };
        append(demo.times(i), "time");
        for (int c = 0; c < kStateDim; ++c) append(demo.positions(i, c), "position");
        for (int c = 0; c < kStateDim && has_velocities; ++c) {
          append((*demo.velocities)(i, c), "velocity");
        }
        text += '\n';
      }
    }
    files_internal::WriteFileAtomically(config_.path, text);
  }

  std::string DoDescribe() const override { return config_.path.string(); }

  DemoCsvWriterConfig config_;
};

}  // namespace

std::unique_ptr<DemoSource> MakeDemoCsvReader(DemoCsvReaderConfig config) {
  return std::make_unique<DemoCsvReader>(std::move(config));
}

std::unique_ptr<DemoSink> MakeDemoCsvWriter(DemoCsvWriterConfig config) {
  return std::make_unique<DemoCsvWriter>(std::move(config));
}

}  // namespace boptgmm
