#pragma once
// What the open checks need from a database file, read without SQLite, so
// that a file we refuse is never handed to SQLite for writing: the 100-byte
// header (https://www.sqlite.org/fileformat.html, section 1.3) and the size.

#include <cstdint>
#include <filesystem>

namespace boptgmm::sqlite {

struct FileHeader {
  /// The file has 0 bytes (a new database to SQLite).
  bool empty = false;
  /// Bytes per page (512 … 65536).
  std::uint32_t page_size = 0;
  std::uint32_t user_version = 0;
  std::uint32_t application_id = 0;
};

/// Reads the header of the existing regular file `path` and checks that the
/// file is whole: an SQLite database is always a whole number of its pages
/// (also in WAL mode, where new pages go to `<path>-wal` and reach the main
/// file whole at a checkpoint), so any other size means it was cut short.
/// @throws TrialStoreError kIo when it cannot be read; kCorrupt when it is
///         not an SQLite file, its page size is invalid, or its size is not
///         a whole number of pages (the message gives the sizes).
FileHeader ReadFileHeader(const std::filesystem::path& path);

}  // namespace boptgmm::sqlite
