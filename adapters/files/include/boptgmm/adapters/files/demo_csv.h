#pragma once
/// @file
/// Demonstrations as CSV (docs/file-formats.md): header `demo,t,x,y,z`,
/// optionally followed by `vx,vy,vz`, then any further columns (ignored). One
/// row per sample; the rows of one demo are contiguous; t in seconds, strictly
/// increasing within a demo; positions in the object frame (metres),
/// velocities in m/s.

#include <filesystem>
#include <memory>

#include "boptgmm/application/ports/demo_sink.h"
#include "boptgmm/application/ports/demo_source.h"

namespace boptgmm {

struct DemoCsvReaderConfig {
  /// The file to read.
  std::filesystem::path path;
};

/// A DemoSource reading the file at each Load(). Load() throws
/// FileAccessError when the file cannot be read and FileFormatError naming
/// the line and column (number and name) of the first problem: a bad header,
/// a missing or extra field, a value that is not a finite number, a demo id
/// that is not an integer or reappears after other demos, non-increasing
/// times, a demo with fewer than 2 samples, or (with the byte offset) a
/// control byte such as NUL anywhere in the file.
std::unique_ptr<DemoSource> MakeDemoCsvReader(DemoCsvReaderConfig config);

struct DemoCsvWriterConfig {
  /// The file to (re)write, by WriteFileAtomically (infrastructure/atomic_file.h).
  std::filesystem::path path;
};

/// A DemoSink writing 3-D demonstrations, demo ids 0, 1, ... in list order,
/// every number in its shortest form that reads back to the same double.
/// Save() throws InvalidArgument for a state dimension other than 3 or a
/// non-finite value, FileAccessError when writing fails (the previous file
/// is then left unchanged).
std::unique_ptr<DemoSink> MakeDemoCsvWriter(DemoCsvWriterConfig config);

}  // namespace boptgmm
