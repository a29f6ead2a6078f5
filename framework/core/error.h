#pragma once
// Errors carry where they happened (file, line or byte offset) and what was expected,
// so a user can fix the input without reading the source.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace nm {

class Error : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// "file: message"
[[noreturn]] void fail(const std::filesystem::path& file, const std::string& message);
// "file:line: message" (text formats)
[[noreturn]] void failAtLine(const std::filesystem::path& file, std::size_t line, const std::string& message);
// "file: byte offset N: message" (binary formats)
[[noreturn]] void failAtOffset(const std::filesystem::path& file, std::uint64_t offset, const std::string& message);

}  // namespace nm
