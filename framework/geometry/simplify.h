#pragma once
// Mesh simplification through meshoptimizer's edge-collapse simplifier.
#include <cstddef>

#include "core/mesh.h"

namespace nm {

struct SimplifyOptions {
    std::size_t targetTriangles = 0;  // when 0, targetRatio decides
    float targetRatio = 0.5f;         // fraction of the input triangles to keep
    bool lockBorders = true;          // open boundaries stay where they are
    float maxRelativeError = 1.0f;    // stop early past this error (fraction of the object's extent)
};

struct SimplifyResult {
    Mesh mesh;                 // welded positions and smooth normals; uvs and tangent frames are dropped
    float relativeError = 0;   // meshoptimizer's deviation estimate as a fraction of the object's extent
    float absoluteError = 0;   // the same in object units
    std::size_t inputTriangles = 0;
};

// Welds vertices at identical positions (attribute seams would otherwise stop collapses), then
// collapses edges until the target triangle count or the error limit is reached. Throws nm::Error
// on an empty mesh or a target of zero triangles.
SimplifyResult simplify(const Mesh& mesh, const SimplifyOptions& options);

}  // namespace nm
