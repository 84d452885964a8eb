#pragma once
// A tiny tmpfs mounted for one test, to make a disk that is full or
// read-only for real (root is not stopped by file permissions). Needs root
// and CAP_SYS_ADMIN; where either is missing, mounted() is false and why()
// says so, for the test to skip with that message.

#include <sys/mount.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>

namespace boptgmm::testing {

class ScratchMount {
 public:
  /// Mounts a tmpfs of `size_bytes` on `directory` (created if missing),
  /// read-only when `read_only`, after copying nothing into it: callers
  /// populate a writable one themselves.
  ScratchMount(const std::filesystem::path& directory, std::size_t size_bytes,
               bool read_only = false)
      : directory_(directory) {
    if (::geteuid() != 0) {
      why_ = "not root: cannot mount a tmpfs";
      return;
    }
    std::filesystem::create_directories(directory_);
    const std::string options = "size=" + std::to_string(size_bytes);
    const unsigned long flags = read_only ? MS_RDONLY : 0;
    if (::mount("tmpfs", directory_.c_str(), "tmpfs", flags, options.c_str()) != 0) {
      why_ = std::string("mount(tmpfs) failed: ") + std::strerror(errno);
      return;
    }
    mounted_ = true;
  }
  ~ScratchMount() {
    if (mounted_) ::umount2(directory_.c_str(), MNT_DETACH);
  }
  ScratchMount(const ScratchMount&) = delete;
  ScratchMount& operator=(const ScratchMount&) = delete;

  /// Remounts read-only (after the caller put files in it).
  bool MakeReadOnly() {
    return mounted_ && ::mount("tmpfs", directory_.c_str(), "tmpfs",
                               MS_REMOUNT | MS_RDONLY, nullptr) == 0;
  }

  bool mounted() const { return mounted_; }
  const std::string& why() const { return why_; }
  const std::filesystem::path& path() const { return directory_; }

 private:
  std::filesystem::path directory_;
  bool mounted_ = false;
  std::string why_;
};

}  // namespace boptgmm::testing
