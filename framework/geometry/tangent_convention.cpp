#include "geometry/tangent_convention.h"

#include "core/error.h"
#include "core/path_util.h"
#include "geometry/mikktspace_tangents.h"
#include "geometry/tangent_frames.h"

namespace nm {

const char* tangentConventionName(TangentConvention c) {
    return c == TangentConvention::MikkTSpace ? "mikktspace" : "nmkit";
}

TangentConvention parseTangentConvention(const std::string& option, const std::string& text, bool allowAuto,
                                         bool* isAuto) {
    if (isAuto) *isAuto = false;
    if (text == "nmkit") return TangentConvention::Nmkit;
    if (text == "mikktspace") return TangentConvention::MikkTSpace;
    if (allowAuto && text == "auto") {
        if (isAuto) *isAuto = true;
        return TangentConvention::Nmkit;
    }
    throw Error(option + ": expected " + (allowAuto ? "auto, nmkit or mikktspace" : "nmkit or mikktspace") + ", got '" +
                text + "'");
}

TangentConvention conventionFor(const Mesh& mesh, const std::filesystem::path& meshFile) {
    if (mesh.hasTangentFrames()) return mesh.tangentConvention;
    const std::string ext = lowerExtension(meshFile);
    return ext == ".gltf" || ext == ".glb" ? TangentConvention::MikkTSpace : TangentConvention::Nmkit;
}

void computeTangents(Mesh& mesh, TangentConvention convention) {
    if (convention == TangentConvention::MikkTSpace) computeMikkTSpaceTangents(mesh);
    else computeTangentFrames(mesh);
}

}  // namespace nm
