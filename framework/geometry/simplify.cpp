#include "geometry/simplify.h"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <meshoptimizer.h>

#include "core/error.h"
#include "geometry/normals.h"

namespace nm {

SimplifyResult simplify(const Mesh& mesh, const SimplifyOptions& options) {
    validate(mesh, "simplify input");
    SimplifyResult result;
    result.inputTriangles = mesh.triangleCount();
    std::size_t target = options.targetTriangles;
    if (target == 0) {
        if (!(options.targetRatio > 0.0f && options.targetRatio <= 1.0f))
            throw Error(fmt::format("simplify: ratio {} is outside (0, 1]", options.targetRatio));
        target = static_cast<std::size_t>(std::lround(options.targetRatio * static_cast<double>(mesh.triangleCount())));
    }
    if (target == 0) throw Error("simplify: the target is zero triangles; expected at least one");

    // Weld by position only: the result carries no uvs or split normals.
    std::vector<unsigned int> remap(mesh.vertexCount());
    const std::size_t unique = meshopt_generateVertexRemap(remap.data(), mesh.indices.data(), mesh.indices.size(),
                                                           mesh.positions.data(), mesh.vertexCount(),
                                                           sizeof(glm::vec3));
    std::vector<glm::vec3> positions(unique);
    meshopt_remapVertexBuffer(positions.data(), mesh.positions.data(), mesh.vertexCount(), sizeof(glm::vec3),
                              remap.data());
    std::vector<unsigned int> indices(mesh.indices.size());
    meshopt_remapIndexBuffer(indices.data(), mesh.indices.data(), mesh.indices.size(), remap.data());

    std::vector<unsigned int> simplified(indices.size());
    float error = 0.0f;
    const std::size_t count = meshopt_simplify(
        simplified.data(), indices.data(), indices.size(), &positions[0].x, unique, sizeof(glm::vec3),
        std::min(3 * target, indices.size()), options.maxRelativeError,
        options.lockBorders ? meshopt_SimplifyLockBorder : 0, &error);
    simplified.resize(count);
    if (count == 0) throw Error("simplify: every triangle collapsed; expected a larger target");

    // Keep only the vertices still referenced, in first-use order.
    std::vector<unsigned int> compact(unique);
    const std::size_t kept =
        meshopt_optimizeVertexFetchRemap(compact.data(), simplified.data(), simplified.size(), unique);
    result.mesh.positions.resize(kept);
    meshopt_remapVertexBuffer(result.mesh.positions.data(), positions.data(), unique, sizeof(glm::vec3),
                              compact.data());
    result.mesh.indices.resize(simplified.size());
    meshopt_remapIndexBuffer(result.mesh.indices.data(), simplified.data(), simplified.size(), compact.data());
    computeSmoothNormals(result.mesh);

    result.relativeError = error;
    result.absoluteError = error * meshopt_simplifyScale(&positions[0].x, unique, sizeof(glm::vec3));
    return result;
}

}  // namespace nm
