#pragma once
// Automatic uv atlas: charts grown on normal cones (cut at sharp creases), each flattened by
// least-squares conformal maps, packed into the unit square with gutters at a target texture size.
#include <cstdint>
#include <memory>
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
// Equals packCharts(chartMesh(mesh, options), options).
UnwrapResult unwrap(const Mesh& mesh, const UnwrapOptions& options = {});

// The two stages of unwrap, so one charting serves several texture sizes: charting and flattening
// do not depend on the size, packing (texel masks, gutters) does.
struct UvChart;  // one flattened chart (uv_atlas.cpp)
struct UvCharts {
    Mesh mesh;  // the input, as charted
    std::shared_ptr<const std::vector<UvChart>> charts;
    std::size_t count() const;
};

// Charts and flattens `mesh` with the options' angle and stretch limits (size and padding unused).
// Throws nm::Error on an invalid mesh.
UvCharts chartMesh(const Mesh& mesh, const UnwrapOptions& options = {});

// Packs charted meshes at the options' size and padding (the other fields unused); any number of
// sizes from one charting. Throws nm::Error on bad size / padding or when the charts cannot be packed.
UnwrapResult packCharts(const UvCharts& charts, const UnwrapOptions& options);

// Measures an existing uv layout at `size` x `size` texels (charts = uv-connected components).
AtlasQuality measureAtlas(const Mesh& mesh, int size);

}  // namespace nm
