#include "boptgmm/infrastructure/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <string>

namespace boptgmm {
namespace {

std::string OsReason(int error_number) { return std::strerror(error_number); }

std::filesystem::path DirectoryOf(const std::filesystem::path& path) {
  return path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
}

// write(2) until everything is out, retrying short writes and interruptions.
// Returns 0 or the errno of the failed write.
int WriteAll(int fd, std::string_view contents) {
  const char* data = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t written = ::write(fd, data, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      return errno;
    }
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  return 0;
}

// Closes the descriptor and removes the temporary file unless released.
class TemporaryFile {
 public:
  TemporaryFile(int fd, std::string path) : fd_(fd), path_(std::move(path)) {}
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;
  ~TemporaryFile() {
    if (fd_ >= 0) ::close(fd_);
    if (!released_) ::unlink(path_.c_str());
  }
  int fd() const { return fd_; }
  const std::string& path() const { return path_; }
  // Returns close()'s result; the descriptor is gone either way.
  int Close() {
    const int result = ::close(fd_);
    fd_ = -1;
    return result;
  }
  void Release() { released_ = true; }

 private:
  int fd_;
  std::string path_;
  bool released_ = false;
};

// `shown` is the path as the caller spelled it, for messages; `target` the
// file actually replaced (a symlink resolved).
TemporaryFile CreateTemporaryBeside(const std::filesystem::path& shown,
                                    const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path directory = DirectoryOf(target);
  // open(O_EXCL) with 0666 lets the umask decide the permissions, as for any
  // newly created file (mkstemp would force 0600).
  for (int attempt = 0; attempt < 100; ++attempt) {
    // Built by appending: GCC 12 warns falsely (-Wrestrict) on "literal" + string.
    std::string name = ".";
    name += target.filename().string();
    name += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
    const std::string path = (directory / name).string();
    const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) return TemporaryFile(fd, path);
    if (errno != EEXIST) {
      throw FileWriteError(shown, "cannot write: creating a temporary file in '" +
                                      directory.string() + "' failed: " + OsReason(errno));
    }
  }
  throw FileWriteError(shown, "cannot write: no free temporary file name in '" +
                                  directory.string() + "'");
}

// A device or FIFO cannot be renamed over; write to it in place.
void WriteInPlace(const std::filesystem::path& shown, std::string_view contents) {
  const int fd = ::open(shown.c_str(), O_WRONLY | O_CLOEXEC);
  if (fd < 0) throw FileWriteError(shown, "cannot write: " + OsReason(errno));
  const int write_error = WriteAll(fd, contents);
  const int close_result = ::close(fd);
  const int close_error = errno;
  if (write_error != 0) throw FileWriteError(shown, "cannot write: " + OsReason(write_error));
  if (close_result != 0) {
    throw FileWriteError(shown, "cannot write: close failed: " + OsReason(close_error));
  }
}

void ReplaceRegularFile(const std::filesystem::path& shown, const std::filesystem::path& target,
                        std::string_view contents) {
  TemporaryFile temporary = CreateTemporaryBeside(shown, target);
  if (const int error = WriteAll(temporary.fd(), contents); error != 0) {
    throw FileWriteError(shown, "cannot write: " + OsReason(error));
  }
  // The data must be on disk before the rename makes it visible, or a crash
  // could leave an empty file under the final name.
  if (::fsync(temporary.fd()) != 0) {
    throw FileWriteError(shown, "cannot write: fsync failed: " + OsReason(errno));
  }
  if (temporary.Close() != 0) {
    throw FileWriteError(shown, "cannot write: close failed: " + OsReason(errno));
  }
  if (::rename(temporary.path().c_str(), target.c_str()) != 0) {
    throw FileWriteError(shown, "cannot write: renaming the temporary file failed: " +
                                    OsReason(errno));
  }
  temporary.Release();

  // Persist the rename itself. Best effort: some file systems refuse fsync on
  // directories, and the new content is already complete either way.
  const int dir_fd = ::open(DirectoryOf(target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

}  // namespace

FileWriteError::FileWriteError(const std::filesystem::path& path, const std::string& detail)
    : ExternalError(path.string() + ": " + detail), path_(path), detail_(detail) {}

bool IsSqliteDatabase(const std::filesystem::path& path) {
  static constexpr char kHeader[16] = {'S', 'Q', 'L', 'i', 't', 'e', ' ', 'f',
                                       'o', 'r', 'm', 'a', 't', ' ', '3', '\0'};
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return false;
  std::array<char, sizeof kHeader> head{};
  std::size_t have = 0;
  struct stat info {};
  // Only a regular file can be a database; reading a FIFO or device could block.
  if (::fstat(fd, &info) == 0 && S_ISREG(info.st_mode)) {
    while (have < head.size()) {
      const ssize_t got = ::read(fd, head.data() + have, head.size() - have);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) break;
      have += static_cast<std::size_t>(got);
    }
  }
  ::close(fd);
  return have == head.size() && std::memcmp(head.data(), kHeader, sizeof kHeader) == 0;
}

void CheckOutputTarget(std::string_view flag, const std::filesystem::path& output,
                       const std::vector<ProtectedInput>& inputs) {
  // Built by appending: GCC 12 warns falsely (-Wrestrict) on "literal" + string.
  std::string refused = "cannot be the ";
  refused += flag;
  refused += " output: ";
  const std::string advice = "; choose another file";
  for (const ProtectedInput& input : inputs) {
    std::error_code ec;
    // equivalent() compares st_dev and st_ino; false (with ec) when either is missing.
    if (std::filesystem::equivalent(output, input.path, ec) && !ec) {
      throw FileWriteError(output, refused + "it is the file read by " + std::string(input.flag) +
                                       " (" + input.path.string() + ")" + advice);
    }
  }
  std::error_code ec;
  if (std::filesystem::is_directory(output, ec)) {
    throw FileWriteError(output, refused + "it is a directory" + advice);
  }
  if (IsSqliteDatabase(output)) {
    throw FileWriteError(output, refused + "it is an SQLite database, which this output would "
                                           "destroy" + advice);
  }
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  std::filesystem::path target = path;
  struct stat info {};
  if (::stat(path.c_str(), &info) == 0) {
    if (S_ISDIR(info.st_mode)) throw FileWriteError(path, "cannot write: " + OsReason(EISDIR));
    if (S_ISCHR(info.st_mode) || S_ISFIFO(info.st_mode)) return WriteInPlace(path, contents);
    if (IsSqliteDatabase(path)) {
      throw FileWriteError(path, "cannot write: it is an SQLite database; refusing to replace "
                                 "it with a file that is not one");
    }
    // Replace what a symlink points to, not the link.
    struct stat link {};
    if (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) {
      std::error_code ec;
      const std::filesystem::path resolved = std::filesystem::canonical(path, ec);
      if (!ec) target = resolved;
    }
  }
  ReplaceRegularFile(path, target, contents);
}

}  // namespace boptgmm
