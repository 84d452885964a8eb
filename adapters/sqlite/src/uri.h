#pragma once
// SQLite URI filenames (https://www.sqlite.org/uri.html), for the opens that
// need query parameters.

#include <filesystem>
#include <string>

namespace boptgmm::sqlite {

/// "file:<absolute path>?<query>", with the '%', '?' and '#' of the path
/// escaped as %XX so that they cannot end or escape the path part.
std::string FileUri(const std::filesystem::path& path, const std::string& query);

}  // namespace boptgmm::sqlite
