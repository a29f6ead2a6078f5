#pragma once
// Automatic uv atlas: charts grown on normal cones (cut at sharp creases), each flattened by
// least-squares conformal maps, packed into the unit square with gutters at a target texture size.
#include <cstdint>
#include <vector>

#include "core/mesh.h"

namespace nm {

struct UnwrapOptions {
    int size = 1024;                 // texture size the gutters and packing are computed for
    int padding = 4;                 // empty texels between any two charts (and half of it at the border)
    float maxChartAngleDeg = 50.0f;  // largest angle between a face normal and its chart's mean normal
    float creaseAngleDeg = 70.0f;    // edges whose dihedral angle exceeds this always cut
    float maxChartStretch = 1.35f;   // charts whose L2 stretch exceeds this are split
};

struct AtlasQuality {
    double utilisation = 0;      // fraction of the size^2 texels whose centre lies in a triangle
    std::size_t charts = 0;
    double l2Stretch = 0;        // Sander et al.'s L2 stretch over the mesh (1 = isometric)
    double angleDistortion = 0;  // area-weighted mean of the larger over the smaller singular value (1 = conformal)
    double areaDistortion = 0;   // area-weighted mean of |log(uv area share / surface area share)|
};

struct UnwrapResult {
    Mesh mesh;                                // the input split along chart boundaries, with uvs
    std::vector<std::uint32_t> chartOfTriangle;
    AtlasQuality quality;
};

// Throws nm::Error on an invalid mesh or options, or when the charts cannot be packed.
// Tangent frames are dropped (they depend on the uvs); positions and normals are kept.
UnwrapResult unwrap(const Mesh& mesh, const UnwrapOptions& options = {});

// Measures an existing uv layout at `size` x `size` texels (charts = uv-connected components).
AtlasQuality measureAtlas(const Mesh& mesh, int size);

}  // namespace nm
