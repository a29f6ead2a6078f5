#pragma once
#include <algorithm>
#include <filesystem>
#include <string>

namespace nm {

// ".PNG" -> ".png": formats are chosen by extension, case-insensitively.
inline std::string lowerExtension(const std::filesystem::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
    return ext;
}

}  // namespace nm
