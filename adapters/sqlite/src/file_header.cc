#include "file_header.h"

#include <array>
#include <cstring>
#include <fstream>
#include <string>
#include <system_error>

#include "connection.h"

namespace boptgmm::sqlite {
namespace {

using Kind = TrialStoreError::Kind;

std::uint32_t BigEndian(const unsigned char* p, int bytes) {
  std::uint32_t value = 0;
  for (int i = 0; i < bytes; ++i) value = (value << 8) | p[i];
  return value;
}

}  // namespace

FileHeader ReadFileHeader(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) ThrowStoreError(Kind::kIo, path, "cannot read the file");
  std::array<unsigned char, 100> header{};
  in.read(reinterpret_cast<char*>(header.data()), header.size());
  const std::streamsize got = in.gcount();
  if (got == 0) return FileHeader{.empty = true};
  static constexpr char kMagic[] = "SQLite format 3";  // with its NUL: 16 bytes
  if (got < 100 || std::memcmp(header.data(), kMagic, sizeof kMagic) != 0) {
    ThrowStoreError(Kind::kCorrupt, path, "is not a bopt-gmm database (not an SQLite file at all)");
  }
  // Offset 16: the page size, big-endian; 1 stands for 65536.
  const std::uint32_t stored = BigEndian(&header[16], 2);
  const std::uint32_t page_size = stored == 1 ? 65536u : stored;
  if (page_size < 512 || page_size > 65536 || (page_size & (page_size - 1)) != 0) {
    ThrowStoreError(Kind::kCorrupt, path,
                    "its header gives a page size of " + std::to_string(stored) +
                        " bytes, which SQLite never writes: the file is damaged");
  }
  std::error_code error;
  const std::uintmax_t size = std::filesystem::file_size(path, error);
  if (error) ThrowStoreError(Kind::kIo, path, "cannot read the file size: " + error.message());
  if (size % page_size != 0) {
    ThrowStoreError(Kind::kCorrupt, path,
                    "is " + std::to_string(size) + " bytes, not a whole number of its " +
                        std::to_string(page_size) + "-byte pages (the last one has " +
                        std::to_string(size % page_size) +
                        " bytes): it was cut short or appended to, and is damaged");
  }
  return FileHeader{.empty = false,
                    .page_size = page_size,
                    .user_version = BigEndian(&header[60], 4),
                    .application_id = BigEndian(&header[68], 4)};
}

}  // namespace boptgmm::sqlite
