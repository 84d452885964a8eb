#pragma once
/// @file
/// Errors of the file adapters. Every message begins with the file's path as
/// the user spelled it, so the CLI can print it as one self-explanatory line.

#include <filesystem>
#include <string>

#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// A file could not be used. what() is "<path>: <detail>".
class FileError : public ExternalError {
 public:
  FileError(const std::filesystem::path& path, const std::string& detail);
  /// The file at fault, as given to the adapter.
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// The operating system refused: missing file, no permission, disk full, a
/// parent that is not a directory. The detail includes strerror's text.
class FileAccessError : public FileError {
 public:
  using FileError::FileError;
};

/// The file was read but its content is malformed. The detail names where:
/// "line L, column C (name)" for CSV, "line L, column C" for JSON syntax and
/// the JSON path (e.g. "covariances[2][1][4]") for JSON content.
class FileFormatError : public FileError {
 public:
  using FileError::FileError;
};

}  // namespace boptgmm
