#pragma once
// Whole-file reads and crash-safe whole-file writes shared by the file adapters.

#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

namespace boptgmm::files_internal {

/// The file's bytes. Throws FileAccessError naming the path and the OS reason.
std::string ReadTextFile(const std::filesystem::path& path);

/// "line L, column C" (1-based) of the 0-based byte offset `offset` in `text`.
std::string LineAndColumn(std::string_view text, std::size_t offset);

/// Throws FileFormatError "<path>: byte offset N (line L, column C): ..." at
/// the first byte that no text file of bopt-gmm may hold: a control byte
/// other than tab, line feed and carriage return (NUL among them, which
/// some parsers take for the end of the input and so ignore what follows).
void RequireTextBytes(std::string_view text, const std::filesystem::path& path);

/// boptgmm::WriteFileAtomically (infrastructure/atomic_file.h) with its
/// failures reported as FileAccessError "<path>: <detail>".
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace boptgmm::files_internal
