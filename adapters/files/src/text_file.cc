#include "text_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "boptgmm/adapters/files/file_error.h"

namespace boptgmm::files_internal {
namespace {

std::string OsReason(int error_number) { return std::strerror(error_number); }

// Closes a descriptor and removes the temporary file unless released.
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

TemporaryFile CreateTemporaryBeside(const std::filesystem::path& target) {
  static std::atomic<unsigned> counter{0};
  const std::filesystem::path directory =
      target.parent_path().empty() ? std::filesystem::path(".") : target.parent_path();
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
      throw FileAccessError(target, "cannot write: creating a temporary file in '" +
                                        directory.string() + "' failed: " + OsReason(errno));
    }
  }
  throw FileAccessError(target, "cannot write: no free temporary file name in '" +
                                    directory.string() + "'");
}

}  // namespace

std::string ReadTextFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw FileAccessError(path, "cannot read: it is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileAccessError(path, "cannot open for reading: " + OsReason(errno));
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) throw FileAccessError(path, "read failed: " + OsReason(errno));
  return std::move(contents).str();
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  TemporaryFile temporary = CreateTemporaryBeside(path);

  // Write everything, retrying short writes and interruptions.
  const char* data = contents.data();
  std::size_t left = contents.size();
  while (left > 0) {
    const ssize_t written = ::write(temporary.fd(), data, left);
    if (written < 0) {
      if (errno == EINTR) continue;
      throw FileAccessError(path, "cannot write: " + OsReason(errno));
    }
    data += written;
    left -= static_cast<std::size_t>(written);
  }
  // The data must be on disk before the rename makes it visible, or a crash
  // could leave an empty file under the final name.
  if (::fsync(temporary.fd()) != 0) {
    throw FileAccessError(path, "cannot write: fsync failed: " + OsReason(errno));
  }
  if (temporary.Close() != 0) {
    throw FileAccessError(path, "cannot write: close failed: " + OsReason(errno));
  }
  if (::rename(temporary.path().c_str(), path.c_str()) != 0) {
    throw FileAccessError(path, "cannot write: renaming the temporary file failed: " +
                                    OsReason(errno));
  }
  temporary.Release();

  // Persist the rename itself. Best effort: some file systems refuse fsync on
  // directories, and the new content is already complete either way.
  const std::filesystem::path directory =
      path.parent_path().empty() ? std::filesystem::path(".") : path.parent_path();
  const int dir_fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir_fd >= 0) {
    ::fsync(dir_fd);
    ::close(dir_fd);
  }
}

}  // namespace boptgmm::files_internal
