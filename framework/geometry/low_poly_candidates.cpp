#include "geometry/low_poly_candidates.h"

#include <algorithm>

#include "geometry/mikktspace_tangents.h"

namespace nm {

LowPolyCandidates::LowPolyCandidates(const Mesh& high, SimplifyOptions simplify, UnwrapOptions unwrap, int largestPack)
    : high_(high), simplify_(simplify), unwrap_(unwrap), largestPack_(largestPack) {}

const SimplifyResult& LowPolyCandidates::simplified(std::size_t triangles) {
    auto it = simplified_.find(triangles);
    if (it == simplified_.end()) {
        SimplifyOptions o = simplify_;
        o.targetTriangles = triangles;
        it = simplified_.emplace(triangles, simplify(high_, o)).first;
    }
    return it->second;
}

std::shared_ptr<const Mesh> LowPolyCandidates::operator()(std::size_t triangles, int size) {
    const int packSize = std::min(size, largestPack_);
    auto& slot = packed_[{triangles, packSize}];
    if (!slot) {
        auto charts = charted_.find(triangles);
        if (charts == charted_.end()) charts = charted_.emplace(triangles, chartMesh(simplified(triangles).mesh, unwrap_)).first;
        UnwrapOptions u = unwrap_;
        u.size = packSize;
        auto low = std::make_shared<Mesh>(packCharts(charts->second, u).mesh);
        computeMikkTSpaceTangents(*low);
        slot = std::move(low);
    }
    return slot;
}

}  // namespace nm
