#include "run_lock_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "connection.h"

namespace boptgmm::sqlite {
namespace {

struct flock ByteOf(std::int64_t run_id, short type) {
  struct flock region {};
  region.l_type = type;
  region.l_whence = SEEK_SET;
  region.l_start = static_cast<off_t>(run_id);
  region.l_len = 1;
  region.l_pid = 0;  // required 0 for OFD locks
  return region;
}

}  // namespace

RunLockFile::RunLockFile(std::filesystem::path path, bool may_create)
    : path_(std::move(path)), may_create_(may_create) {}

RunLockFile::~RunLockFile() {
  if (fd_ >= 0) ::close(fd_);
}

bool RunLockFile::EnsureOpen() {
  if (fd_ >= 0) return true;
  // Read-only stores open O_RDONLY: F_OFD_GETLK needs no write access.
  const int flags = may_create_ ? (O_RDWR | O_CREAT | O_CLOEXEC) : (O_RDONLY | O_CLOEXEC);
  fd_ = ::open(path_.c_str(), flags, 0666);
  if (fd_ >= 0) return true;
  const int error = errno;
  if (!may_create_ && error == ENOENT) return false;
  ThrowStoreError(error == EACCES || error == EROFS || error == EPERM
                      ? TrialStoreError::Kind::kReadOnly
                      : TrialStoreError::Kind::kIo,
                  path_, std::string("cannot open the run lock file: ") + std::strerror(error));
}

bool RunLockFile::TryLock(std::int64_t run_id) {
  EnsureOpen();
  struct flock region = ByteOf(run_id, F_WRLCK);
  if (::fcntl(fd_, F_OFD_SETLK, &region) == 0) return true;
  const int error = errno;
  if (error == EAGAIN || error == EACCES) return false;
  ThrowStoreError(TrialStoreError::Kind::kIo, path_,
                  "cannot lock run id " + std::to_string(run_id) + ": " + std::strerror(error));
}

void RunLockFile::Unlock(std::int64_t run_id) noexcept {
  if (fd_ < 0) return;
  struct flock region = ByteOf(run_id, F_UNLCK);
  ::fcntl(fd_, F_OFD_SETLK, &region);
}

bool RunLockFile::IsLockedElsewhere(std::int64_t run_id) {
  if (!EnsureOpen()) return false;
  struct flock region = ByteOf(run_id, F_WRLCK);
  if (::fcntl(fd_, F_OFD_GETLK, &region) != 0) {
    const int error = errno;
    ThrowStoreError(TrialStoreError::Kind::kIo, path_,
                    "cannot probe the lock of run id " + std::to_string(run_id) + ": " +
                        std::strerror(error));
  }
  return region.l_type != F_UNLCK;
}

}  // namespace boptgmm::sqlite
