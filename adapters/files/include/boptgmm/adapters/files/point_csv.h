#pragma once
/// @file
/// Query points and predicted velocities as CSV (docs/file-formats.md).
/// Points: a header naming |S| columns (e.g. `x,y,z`), then one state per row
/// (metres, object frame). Velocities: header `vx,vy,vz` (for |S| <= 3;
/// `v1,...,vn` otherwise), one row per point, every number in its shortest
/// form that reads back to the same double.

#include <filesystem>
#include <memory>
#include <ostream>
#include <string>

#include "boptgmm/application/ports/point_source.h"
#include "boptgmm/application/ports/velocity_sink.h"

namespace boptgmm {

struct PointCsvReaderConfig {
  /// The file to read.
  std::filesystem::path path;
};

/// A PointSource reading the file at each Load(state_dim). Throws
/// FileAccessError when the file cannot be read and FileFormatError naming the
/// line and column when the header does not have state_dim columns, a row has
/// the wrong number of fields or a value is not a finite number.
std::unique_ptr<PointSource> MakePointCsvReader(PointCsvReaderConfig config);

struct VelocityCsvWriterConfig {
  /// The file to (re)write; written atomically (temporary file, fsync, rename).
  std::filesystem::path path;
};

/// A VelocitySink writing a file. Write() throws FileAccessError when writing
/// fails (the previous file is then left unchanged).
std::unique_ptr<VelocitySink> MakeVelocityCsvWriter(VelocityCsvWriterConfig config);

/// A VelocitySink writing to `out` (e.g. std::cout), which must outlive it;
/// `name` (e.g. "<stdout>") is used in messages. Write() throws
/// FileAccessError when the stream fails.
std::unique_ptr<VelocitySink> MakeVelocityCsvStreamWriter(std::ostream& out, std::string name);

}  // namespace boptgmm
