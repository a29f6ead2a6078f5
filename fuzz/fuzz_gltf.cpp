// libFuzzer target: readMesh of a glTF file. The first byte picks .glb (even) or .gltf (odd), the
// rest is the file (see support.h for what counts as a bug).
#include "support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    if (size < 1) return 0;
    nm::fuzz::fuzzMeshReader(data + 1, size - 1, data[0] % 2 ? ".gltf" : ".glb");
    return 0;
}
