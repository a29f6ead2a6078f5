#pragma once
// The low-poly meshes `nmkit pipeline` chooses among: simplify -> chart -> pack -> MikkTSpace tangents,
// each stage made once per triangle budget (and packing once per size), since the calibration asks
// for many (budget, size) pairs.
#include <cstddef>
#include <map>
#include <memory>
#include <utility>

#include "core/mesh.h"
#include "geometry/simplify.h"
#include "geometry/uv_atlas.h"

namespace nm {

class LowPolyCandidates {
public:
    // Packing at large sizes costs seconds (1.6 s at 1024^2, 9 s at 2048^2 for the bunny at 2k
    // triangles), so layouts are packed at most at `largestPack` and larger maps take that layout as
    // it is (its padding grows with the map). Keeps a reference to `high`.
    LowPolyCandidates(const Mesh& high, SimplifyOptions simplify, UnwrapOptions unwrap, int largestPack = 512);
    LowPolyCandidates(Mesh&&, SimplifyOptions, UnwrapOptions, int) = delete;

    // The simplified mesh for a triangle budget.
    const SimplifyResult& simplified(std::size_t triangles);
    // The unwrapped mesh with MikkTSpace tangents for a budget and a map size.
    std::shared_ptr<const Mesh> operator()(std::size_t triangles, int size);

private:
    const Mesh& high_;
    SimplifyOptions simplify_;
    UnwrapOptions unwrap_;
    int largestPack_;
    std::map<std::size_t, SimplifyResult> simplified_;
    std::map<std::size_t, UvCharts> charted_;
    std::map<std::pair<std::size_t, int>, std::shared_ptr<const Mesh>> packed_;
};

}  // namespace nm
