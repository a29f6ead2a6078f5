#pragma once
// A pre-flight check of an OpenEXR file's header, before OpenImageIO/OpenEXR parse it. OpenEXR 3.1
// allocates whatever an attribute's size field claims (a 100-byte file asked for 1.9 GB) and sizes
// its chunk offset table from the data window; this check rejects such lies from the bytes alone.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>

namespace nm {

// True when the bytes start with the OpenEXR magic number.
bool looksLikeExr(std::span<const std::uint8_t> bytes);

// Checks the headers in `prefix` (the file's first bytes; `fileSize` is the whole file's). Throws
// nm::Error naming `path`, the byte offset and what was expected when an attribute runs past the end
// of the file or has a negative size, any data window of a part (a header may repeat the attribute)
// is empty, holds more than `maxValues` pixels or is wider or taller than `maxSide`, or the file is
// too short for its chunk offset table.
void checkExrHeader(std::span<const std::uint8_t> prefix, std::uint64_t fileSize, const std::filesystem::path& path,
                    std::uint64_t maxValues, int maxSide);

}  // namespace nm
