#include "core/error.h"

#include <fmt/format.h>

namespace nm {

void fail(const std::filesystem::path& file, const std::string& message) {
    throw Error(fmt::format("{}: {}", file.string(), message));
}

void failAtLine(const std::filesystem::path& file, std::size_t line, const std::string& message) {
    throw Error(fmt::format("{}:{}: {}", file.string(), line, message));
}

void failAtOffset(const std::filesystem::path& file, std::uint64_t offset, const std::string& message) {
    throw Error(fmt::format("{}: byte offset {}: {}", file.string(), offset, message));
}

}  // namespace nm
