#pragma once
/// @file
/// Query points and predicted velocities as CSV (docs/file-formats.md).
/// Points: a header naming |S| columns (any non-empty names, e.g. `x,y,z`;
/// a first line whose every field is a number is a missing header), then one
/// state per row (metres, object frame). Velocities: header `vx,vy,vz` (for |S| <= 3;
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
/// line and column when the header is missing or does not have state_dim
/// columns, a row has the wrong number of fields, a value is not a finite
/// number, or (with the byte offset) the file holds a control byte such as NUL.
std::unique_ptr<PointSource> MakePointCsvReader(PointCsvReaderConfig config);

struct VelocityCsvWriterConfig {
  /// The file to (re)write, by WriteFileAtomically (infrastructure/atomic_file.h).
  std::filesystem::path path;
};

/// A VelocitySink writing a file. Write() throws FileAccessError when writing
/// fails (the previous file is then left unchanged) and InvalidArgument, before
/// writing anything, for a non-finite velocity, which the format cannot hold.
std::unique_ptr<VelocitySink> MakeVelocityCsvWriter(VelocityCsvWriterConfig config);

/// A VelocitySink writing to `out` (e.g. std::cout), which must outlive it;
/// `name` (e.g. "<stdout>") is used in messages. Write() throws
/// FileAccessError when the stream fails, InvalidArgument as the file writer.
std::unique_ptr<VelocitySink> MakeVelocityCsvStreamWriter(std::ostream& out, std::string name);

}  // namespace boptgmm
