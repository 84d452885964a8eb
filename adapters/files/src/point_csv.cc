#include "boptgmm/adapters/files/point_csv.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/domain/errors.h"
#include "csv.h"
#include "text_file.h"

namespace boptgmm {
namespace {

using files_internal::CsvRow;
using files_internal::FailAt;

std::string ExampleHeader(int state_dim) {
  if (state_dim == 3) return "x,y,z";
  std::string names;
  for (int i = 0; i < state_dim; ++i) names += (i ? ",s" : "s") + std::to_string(i + 1);
  return names;
}

std::string VelocityHeader(Eigen::Index state_dim) {
  static constexpr const char* kNames[] = {"vx", "vy", "vz"};
  std::string header;
  for (Eigen::Index i = 0; i < state_dim; ++i) {
    if (i) header += ',';
    if (state_dim <= 3) {
      header += kNames[i];
    } else {
      header += 'v';
      header += std::to_string(i + 1);
    }
  }
  return header + '\n';
}

// The velocity reader refuses non-finite numbers, so the writer never makes one.
std::string FormatVelocities(const Eigen::MatrixXd& velocities) {
  std::string text = VelocityHeader(velocities.cols());
  for (Eigen::Index i = 0; i < velocities.rows(); ++i) {
    for (Eigen::Index c = 0; c < velocities.cols(); ++c) {
      if (!std::isfinite(velocities(i, c))) {
        throw InvalidArgument("velocity CSV: row " + std::to_string(i + 1) + ", column " +
                              std::to_string(c + 1) + " is not finite; the format holds "
                              "finite numbers only");
      }
      if (c) text += ',';
      files_internal::AppendNumber(velocities(i, c), &text);
    }
    text += '\n';
  }
  return text;
}

class PointCsvReader final : public PointSource {
 public:
  explicit PointCsvReader(PointCsvReaderConfig config) : config_(std::move(config)) {}

 private:
  Eigen::MatrixXd DoLoad(int state_dim) override {
    const std::filesystem::path& path = config_.path;
    const std::string text = files_internal::ReadTextFile(path);
    files_internal::RequireTextBytes(text, path);
    const std::vector<CsvRow> rows = files_internal::SplitCsv(text);
    const std::string example = ExampleHeader(state_dim);
    if (rows.empty()) {
      throw FileFormatError(path, "line 1: the file is empty; expected a header such as " +
                                      example);
    }
    const CsvRow& header = rows.front();
    const int columns = static_cast<int>(header.fields.size());
    // Any non-empty names make a header (`x,1,z` too); only a line whose
    // every field is a number is taken for data with the header missing.
    if (std::all_of(header.fields.begin(), header.fields.end(), files_internal::LooksLikeNumber)) {
      FailAt(path, header.line, 1, "",
             "expected a header line naming the " + std::to_string(state_dim) +
                 " columns (e.g. " + example + "), got a line of numbers");
    }
    for (int c = 0; c < columns; ++c) {
      if (header.fields[c].empty()) FailAt(path, header.line, c + 1, "", "empty column name");
    }
    if (columns != state_dim) {
      throw FileFormatError(path, "line " + std::to_string(header.line) + ": the header has " +
                                      std::to_string(columns) + " columns, the policy's state has " +
                                      std::to_string(state_dim) + " (e.g. " + example + ")");
    }

    Eigen::MatrixXd points(static_cast<Eigen::Index>(rows.size() - 1), state_dim);
    for (std::size_t r = 1; r < rows.size(); ++r) {
      const CsvRow& row = rows[r];
      files_internal::CheckFieldCount(row, header.fields, path);
      for (int c = 0; c < state_dim; ++c) {
        points(static_cast<Eigen::Index>(r - 1), c) = files_internal::ParseFiniteNumber(
            row.fields[c], path, row.line, c + 1, header.fields[c]);
      }
    }
    return points;
  }

  std::string DoDescribe() const override { return config_.path.string(); }

  PointCsvReaderConfig config_;
};

class VelocityCsvFileWriter final : public VelocitySink {
 public:
  explicit VelocityCsvFileWriter(VelocityCsvWriterConfig config) : config_(std::move(config)) {}

 private:
  void DoWrite(const Eigen::MatrixXd& velocities) override {
    files_internal::WriteFileAtomically(config_.path, FormatVelocities(velocities));
  }
  std::string DoDescribe() const override { return config_.path.string(); }

  VelocityCsvWriterConfig config_;
};

class VelocityCsvStreamWriter final : public VelocitySink {
 public:
  VelocityCsvStreamWriter(std::ostream& out, std::string name)
      : out_(out), name_(std::move(name)) {}

 private:
  void DoWrite(const Eigen::MatrixXd& velocities) override {
    const std::string text = FormatVelocities(velocities);
    out_.write(text.data(), static_cast<std::streamsize>(text.size()));
    out_.flush();
    if (!out_) throw FileAccessError(name_, "cannot write the velocities");
  }
  std::string DoDescribe() const override { return name_; }

  std::ostream& out_;
  std::string name_;
};

}  // namespace

std::unique_ptr<PointSource> MakePointCsvReader(PointCsvReaderConfig config) {
  return std::make_unique<PointCsvReader>(std::move(config));
}

std::unique_ptr<VelocitySink> MakeVelocityCsvWriter(VelocityCsvWriterConfig config) {
  return std::make_unique<VelocityCsvFileWriter>(std::move(config));
}

std::unique_ptr<VelocitySink> MakeVelocityCsvStreamWriter(std::ostream& out, std::string name) {
  return std::make_unique<VelocityCsvStreamWriter>(out, std::move(name));
}

}  // namespace boptgmm
