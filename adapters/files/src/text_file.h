#pragma once
// Whole-file reads and crash-safe whole-file writes shared by the file adapters.

#include <filesystem>
#include <string>
#include <string_view>

namespace boptgmm::files_internal {

/// The file's bytes. Throws FileAccessError naming the path and the OS reason.
std::string ReadTextFile(const std::filesystem::path& path);

/// Replaces `path` with `contents` atomically: writes a temporary file in the
/// same directory, fsyncs it, renames it over `path` and fsyncs the directory.
/// On any failure the temporary file is removed, the previous file is left as
/// it was, and FileAccessError names the path and the OS reason.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace boptgmm::files_internal
