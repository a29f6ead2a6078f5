#include "core/file_bytes.h"

#include <cstdio>
#include <memory>

#include "core/error.h"

namespace nm {

std::vector<char> readWholeFile(const std::filesystem::path& path) {
    const std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
    if (!file) fail(path, "cannot open the file for reading");
    std::error_code error;
    const auto expected = std::filesystem::file_size(path, error);
    if (error) fail(path, "cannot read the file's size: " + error.message());
    // The size is a hint (the file may change underneath): read until the end either way.
    std::vector<char> bytes(static_cast<std::size_t>(expected));
    std::size_t filled = std::fread(bytes.data(), 1, bytes.size(), file.get());
    for (char chunk[1 << 16];;) {
        const std::size_t got = std::fread(chunk, 1, sizeof chunk, file.get());
        if (got == 0) break;
        bytes.resize(filled);
        bytes.insert(bytes.end(), chunk, chunk + got);
        filled = bytes.size();
    }
    if (std::ferror(file.get())) fail(path, "cannot read the file");
    bytes.resize(filled);
    return bytes;
}

}  // namespace nm
