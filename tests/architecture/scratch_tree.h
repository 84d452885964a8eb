#pragma once
// A scratch directory tree for the architecture tests, removed when the test
// ends.

#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace boptgmm::architecture {

class ScratchTree {
 public:
  ScratchTree() {
    std::random_device rd;  // test-only: a unique directory name
    root_ = std::filesystem::temp_directory_path() / ("boptgmm-arch-" + std::to_string(rd()));
    std::filesystem::create_directories(root_);
  }
  ~ScratchTree() { std::filesystem::remove_all(root_); }
  ScratchTree(const ScratchTree&) = delete;
  ScratchTree& operator=(const ScratchTree&) = delete;

  /// Writes `text` to `relative` (below the root), creating its directories.
  void Write(const std::string& relative, const std::string& text) const {
    std::filesystem::create_directories((root_ / relative).parent_path());
    std::ofstream(root_ / relative) << text;
  }
  const std::filesystem::path& root() const { return root_; }

 private:
  std::filesystem::path root_;
};

}  // namespace boptgmm::architecture
