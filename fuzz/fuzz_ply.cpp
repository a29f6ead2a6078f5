// libFuzzer target: readMesh of a .ply file (see support.h for what counts as a bug).
#include "support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    nm::fuzz::fuzzMeshReader(data, size, ".ply");
    return 0;
}
