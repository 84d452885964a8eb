#include "boptgmm/adapters/files/file_error.h"

namespace boptgmm {

FileError::FileError(const std::filesystem::path& path, const std::string& detail)
    : ExternalError(path.string() + ": " + detail), path_(path) {}

}  // namespace boptgmm
