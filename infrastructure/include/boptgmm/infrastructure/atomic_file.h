#pragma once
/// @file
/// The one way bopt-gmm writes a user's file (policy JSON, demo, point,
/// velocity and trajectory CSV, SVG plots): crash-safe whole-file
/// replacement, plus the checks that keep an output from destroying an input.
/// The SQLite trial store is the one file written otherwise (by SQLite).

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "boptgmm/domain/errors.h"

namespace boptgmm {

/// A file could not be written, or must not be. what() is "<path>: <detail>".
class FileWriteError : public ExternalError {
 public:
  FileWriteError(const std::filesystem::path& path, const std::string& detail);
  /// The file that was to be written, as the caller spelled it.
  const std::filesystem::path& path() const { return path_; }
  /// what() without the leading "<path>: ".
  const std::string& detail() const { return detail_; }

 private:
  std::filesystem::path path_;
  std::string detail_;
};

/// True when the file at `path` exists and begins with SQLite's 16-byte
/// header "SQLite format 3\0" (whatever its name). False when it cannot be read.
bool IsSqliteDatabase(const std::filesystem::path& path);

/// A file the caller reads and an output must therefore not replace, with
/// the flag that named it (e.g. {"--db", "runs.db"}).
struct ProtectedInput {
  std::string_view flag;
  std::filesystem::path path;
};

/// Checks, before any work is done, that the output named by `flag` (e.g.
/// "--out") may be replaced by a non-database file. Refuses `output` when it
/// is the same file as one of `inputs` (same device and inode, so a symlink,
/// a hard link or another spelling of the path counts), a directory, or an
/// existing SQLite database. A missing output passes; whether it can be
/// written is found out by WriteFileAtomically.
/// @throws FileWriteError "<output>: cannot be the <flag> output: <reason>;
///         choose another file".
void CheckOutputTarget(std::string_view flag, const std::filesystem::path& output,
                       const std::vector<ProtectedInput>& inputs = {});

/// Replaces the file at `path` with `contents`.
///
/// A regular file (or a missing one) is replaced atomically: the bytes go to
/// `.<name>.tmp.<pid>.<n>` in the target's directory (created with O_EXCL,
/// mode 0666 less the umask), which is fsynced, closed and renamed over the
/// target; then the directory is fsynced (best effort: some file systems
/// refuse). A symlink is followed, so the file it points to is replaced and
/// the link kept. A character device or FIFO (`/dev/stdout`, `/dev/null`) is
/// written directly, since it cannot be renamed over.
///
/// Refused before anything is written: a directory ("Is a directory") and an
/// existing SQLite database (an output of bopt-gmm is never a database).
/// On any failure the temporary file is removed, the previous file is left
/// as it was, and FileWriteError says "<path>: cannot write: <step>:
/// <strerror text>", e.g. "No space left on device".
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

}  // namespace boptgmm
