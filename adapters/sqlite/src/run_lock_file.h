#pragma once
// Run locks as open-file-description locks (fcntl F_OFD_SETLK, Linux ≥ 3.15)
// on one byte per run of a sidecar file `<database>.locks`: byte `run id`.
// The kernel drops them when the last descriptor of the description closes,
// which includes the death of the process by any signal, so a crash never
// leaves a run locked. Unlike classic POSIX record locks they belong to the
// open file description, not the process: two stores in one process conflict
// as two processes would, and closing some other descriptor of the same file
// (SQLite does this) does not drop them.

#include <cstdint>
#include <filesystem>

namespace boptgmm::sqlite {

/// The sidecar file of one store. Not copyable or movable.
class RunLockFile {
 public:
  /// `may_create`: false for read-only stores, which never create the file.
  RunLockFile(std::filesystem::path path, bool may_create);
  ~RunLockFile();
  RunLockFile(const RunLockFile&) = delete;
  RunLockFile& operator=(const RunLockFile&) = delete;
  RunLockFile(RunLockFile&&) = delete;
  RunLockFile& operator=(RunLockFile&&) = delete;

  const std::filesystem::path& path() const { return path_; }

  /// Takes the lock of byte `run_id` without waiting: false when another
  /// open file description holds it. @throws TrialStoreError (kReadOnly, kIo).
  bool TryLock(std::int64_t run_id);
  /// Releases it (no effect when not held here).
  void Unlock(std::int64_t run_id) noexcept;
  /// Whether another open file description holds byte `run_id`; false when
  /// the file does not exist and may not be created.
  /// @throws TrialStoreError kIo.
  bool IsLockedElsewhere(std::int64_t run_id);

 private:
  // Opens the file on first use; false when it is absent and !may_create_.
  bool EnsureOpen();

  std::filesystem::path path_;
  bool may_create_;
  int fd_ = -1;
};

}  // namespace boptgmm::sqlite
