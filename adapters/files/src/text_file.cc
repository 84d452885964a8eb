#include "text_file.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "boptgmm/adapters/files/file_error.h"
#include "boptgmm/infrastructure/atomic_file.h"

namespace boptgmm::files_internal {

std::string ReadTextFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw FileAccessError(path, "cannot read: it is a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw FileAccessError(path, std::string("cannot open for reading: ") + std::strerror(errno));
  std::ostringstream contents;
  contents << in.rdbuf();
  if (in.bad()) throw FileAccessError(path, std::string("read failed: ") + std::strerror(errno));
  return std::move(contents).str();
}

std::string LineAndColumn(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  const std::size_t line = 1 + static_cast<std::size_t>(
                                   std::count(text.begin(), text.begin() + offset, '\n'));
  const std::size_t last_newline = text.rfind('\n', offset == 0 ? 0 : offset - 1);
  const std::size_t column = (last_newline == std::string_view::npos || offset == 0)
                                 ? offset + 1
                                 : offset - last_newline;
  return "line " + std::to_string(line) + ", column " + std::to_string(column);
}

void RequireTextBytes(std::string_view text, const std::filesystem::path& path) {
  const auto bad = std::find_if(text.begin(), text.end(), [](char c) {
    const auto byte = static_cast<unsigned char>(c);
    return byte < 0x20 && byte != '\t' && byte != '\n' && byte != '\r';
  });
  if (bad == text.end()) return;
  const auto offset = static_cast<std::size_t>(bad - text.begin());
  char code[8];
  std::snprintf(code, sizeof code, "0x%02X", static_cast<unsigned>(static_cast<unsigned char>(*bad)));
  throw FileFormatError(path, "byte offset " + std::to_string(offset) + " (" +
                                  LineAndColumn(text, offset) + "): control byte " + code +
                                  (*bad == '\0' ? " (NUL)" : "") +
                                  " cannot appear in a text file; the file is damaged");
}

void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  try {
    boptgmm::WriteFileAtomically(path, contents);
  } catch (const FileWriteError& e) {
    throw FileAccessError(e.path(), e.detail());
  }
}

}  // namespace boptgmm::files_internal
