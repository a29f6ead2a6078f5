#pragma once
// Every mesh reader parses from memory: one read of the whole file.
#include <filesystem>
#include <vector>

namespace nm {

// The file's bytes; throws nm::Error naming the file when it cannot be opened or read.
std::vector<char> readWholeFile(const std::filesystem::path& path);

}  // namespace nm
