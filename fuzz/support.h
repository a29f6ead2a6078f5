#pragma once
// What every fuzz target shares: the input goes to a scratch file (the readers take paths), nm::Error
// is the expected outcome for bad input, and anything else is a bug that aborts so libFuzzer keeps
// the input: another exception type, or a mesh that readMesh accepted but that fails nm::validate,
// does not survive a write/read round trip, or gives non-finite or non-unit normals and tangent frames.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

#include "core/mesh.h"

namespace nm::fuzz {

// Writes the input to this process's scratch file with `extension` (in /dev/shm when it exists).
std::filesystem::path inputFile(const std::uint8_t* data, std::size_t size, const std::string& extension);

// fuzz_image's first input byte picks one of these (make_seeds writes its seeds the same way): the
// formats readImage reads, each once.
inline constexpr const char* kImageExtensions[] = {".png", ".tga", ".exr", ".tif", ".jpg", ".hdr"};
inline constexpr std::size_t kImageExtensionCount = sizeof kImageExtensions / sizeof kImageExtensions[0];

// Prints `what` and aborts.
[[noreturn]] void bug(const std::string& what);

// readMesh of the input as a file with `extension`; checks the mesh when the read succeeds.
void fuzzMeshReader(const std::uint8_t* data, std::size_t size, const std::string& extension);

// The checks above on a mesh a reader returned.
void checkMesh(const Mesh& mesh, const std::filesystem::path& source);

}  // namespace nm::fuzz
