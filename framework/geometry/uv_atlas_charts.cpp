// The uv atlas's first stage: charts grown, flattened, cut, merged and aligned (uv_atlas_stages.h).
#include "geometry/uv_atlas_stages.h"

#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fmt/format.h>
#include <numeric>
#include <queue>
#include <unordered_map>

#include "core/error.h"
#include "core/union_find.h"

namespace nm::atlas {

Stretch triangleStretch(const glm::dvec3& p0, const glm::dvec3& p1, const glm::dvec3& p2, const glm::dvec2& q0,
                        const glm::dvec2& q1, const glm::dvec2& q2) {
    const double a2 = (q1.x - q0.x) * (q2.y - q0.y) - (q2.x - q0.x) * (q1.y - q0.y);
    if (a2 == 0.0) return {std::numeric_limits<double>::infinity(), 0.0, 0.0};
    const glm::dvec3 ss = (p0 * (q1.y - q2.y) + p1 * (q2.y - q0.y) + p2 * (q0.y - q1.y)) / a2;
    const glm::dvec3 st = (p0 * (q2.x - q1.x) + p1 * (q0.x - q2.x) + p2 * (q1.x - q0.x)) / a2;
    const double a = glm::dot(ss, ss), b = glm::dot(ss, st), c = glm::dot(st, st);
    const double root = std::sqrt((a - c) * (a - c) + 4.0 * b * b);
    return {0.5 * (a + c + root), std::max(0.0, 0.5 * (a + c - root)), 0.5 * a2};
}

namespace {

// ---------------------------------------------------------------------------------------------
// Surface topology: vertices welded by position, triangle neighbours across manifold edges.

struct Topology {
    std::vector<std::uint32_t> weld;               // mesh vertex -> welded id
    std::size_t weldedCount = 0;
    std::vector<std::array<int, 3>> neighbour;     // across edge (k, k+1), or -1
    std::vector<std::array<bool, 3>> crease;       // edge k is a sharp crease (or no neighbour)
    std::vector<glm::dvec3> normal;                // unit face normal (zero when degenerate)
    std::vector<glm::dvec3> smoothNormal;          // averaged over neighbours: what charts are grown on
    std::vector<double> area;
    std::vector<glm::dvec3> centroid;
    std::vector<std::array<std::uint32_t, 3>> corner;  // welded vertex ids per face
    std::vector<std::array<double, 3>> angle;          // surface angle at each corner
    std::vector<int> facesAtVertex;                    // per welded vertex
};

struct PositionHash {
    std::size_t operator()(const glm::vec3& p) const {
        std::uint32_t b[3];
        std::memcpy(b, &p, sizeof b);
        return (b[0] * 73856093u) ^ (b[1] * 19349663u) ^ (b[2] * 83492791u);
    }
};

Topology buildTopology(const Mesh& mesh, double creaseCos, int smoothingRounds) {
    Topology t;
    const std::size_t tris = mesh.triangleCount();
    t.weld.resize(mesh.vertexCount());
    std::unordered_map<glm::vec3, std::uint32_t, PositionHash> ids;
    ids.reserve(mesh.vertexCount());
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v)
        t.weld[v] = ids.emplace(mesh.positions[v], static_cast<std::uint32_t>(ids.size())).first->second;
    t.weldedCount = ids.size();

    t.normal.resize(tris);
    t.area.resize(tris);
    t.centroid.resize(tris);
    for (std::size_t f = 0; f < tris; ++f) {
        const glm::dvec3 a = mesh.positions[mesh.indices[3 * f]], b = mesh.positions[mesh.indices[3 * f + 1]],
                         c = mesh.positions[mesh.indices[3 * f + 2]];
        const glm::dvec3 n = glm::cross(b - a, c - a);
        const double len = glm::length(n);
        t.area[f] = 0.5 * len;
        t.normal[f] = len > 0 ? n / len : glm::dvec3(0.0);
        t.centroid[f] = (a + b + c) / 3.0;
    }
    t.corner.resize(tris);
    t.angle.resize(tris);
    t.facesAtVertex.assign(t.weldedCount, 0);
    for (std::size_t f = 0; f < tris; ++f)
        for (int k = 0; k < 3; ++k) {
            t.corner[f][k] = t.weld[mesh.indices[3 * f + k]];
            ++t.facesAtVertex[t.corner[f][k]];
            const glm::dvec3 p = mesh.positions[mesh.indices[3 * f + k]];
            const glm::dvec3 e1 = glm::dvec3(mesh.positions[mesh.indices[3 * f + (k + 1) % 3]]) - p;
            const glm::dvec3 e2 = glm::dvec3(mesh.positions[mesh.indices[3 * f + (k + 2) % 3]]) - p;
            t.angle[f][k] = std::atan2(glm::length(glm::cross(e1, e2)), glm::dot(e1, e2));
        }

    // Directed welded edge -> (triangle, edge slot); a manifold edge meets its reverse exactly once.
    std::unordered_map<std::uint64_t, std::pair<int, int>> directed;
    std::unordered_map<std::uint64_t, int> uses;
    directed.reserve(3 * tris);
    auto key = [](std::uint32_t a, std::uint32_t b) { return (static_cast<std::uint64_t>(a) << 32) | b; };
    for (std::size_t f = 0; f < tris; ++f)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = t.weld[mesh.indices[3 * f + k]], b = t.weld[mesh.indices[3 * f + (k + 1) % 3]];
            directed[key(a, b)] = {static_cast<int>(f), k};
            ++uses[key(std::min(a, b), std::max(a, b))];
        }
    t.neighbour.assign(tris, {-1, -1, -1});
    t.crease.assign(tris, {true, true, true});
    for (std::size_t f = 0; f < tris; ++f)
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t a = t.weld[mesh.indices[3 * f + k]], b = t.weld[mesh.indices[3 * f + (k + 1) % 3]];
            if (a == b || uses[key(std::min(a, b), std::max(a, b))] != 2) continue;
            auto it = directed.find(key(b, a));
            if (it == directed.end()) continue;  // inconsistently oriented neighbours: cut
            const int g = it->second.first;
            t.neighbour[f][k] = g;
            const bool degenerate = t.area[f] == 0.0 || t.area[g] == 0.0;
            t.crease[f][k] = !degenerate && glm::dot(t.normal[f], t.normal[g]) < creaseCos;
        }
    // Scanned surfaces have noisy face normals; a few rounds of neighbour averaging (never across
    // creases) keep that noise from cracking charts while real curvature stays.
    t.smoothNormal = t.normal;
    for (int round = 0; round < smoothingRounds; ++round) {
        std::vector<glm::dvec3> next(tris);
        for (std::size_t f = 0; f < tris; ++f) {
            glm::dvec3 sum = t.smoothNormal[f] * t.area[f];
            for (int k = 0; k < 3; ++k)
                if (const int g = t.neighbour[f][k]; g >= 0 && !t.crease[f][k]) sum += t.smoothNormal[g] * t.area[g];
            const double len = glm::length(sum);
            next[f] = len > 0 ? sum / len : t.normal[f];
        }
        t.smoothNormal = std::move(next);
    }
    return t;
}

// ---------------------------------------------------------------------------------------------
// Charts grown from seeds while face normals stay within a cone around the chart's mean normal.

std::vector<std::vector<int>> growCharts(const Topology& topo, double coneCos) {
    const int tris = static_cast<int>(topo.area.size());
    std::vector<int> chartOf(tris, -1);
    std::vector<int> order(tris);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return topo.area[a] > topo.area[b]; });
    std::vector<std::vector<int>> charts;
    // Per welded vertex, for the chart being grown: faces and surface angle it has there.
    std::vector<int> stamp(topo.weldedCount, -1), facesIn(topo.weldedCount, 0);
    std::vector<double> angleIn(topo.weldedCount, 0.0);
    constexpr double kMaxBoundaryAngle = 2.0 * kPi * 345.0 / 360.0;
    constexpr double compactness = 0.4;  // weight of the distance from the chart centre against normal deviation
    struct Candidate {
        double cost;
        int face;
        bool operator<(const Candidate& o) const { return cost > o.cost || (cost == o.cost && face > o.face); }
    };
    for (int seed : order) {
        if (chartOf[seed] >= 0) continue;
        const int id = static_cast<int>(charts.size());
        charts.emplace_back();
        std::vector<int>& chart = charts.back();
        glm::dvec3 normalSum(0.0), centroidSum(0.0);
        double areaSum = 0.0;
        auto touch = [&](std::uint32_t v) {
            if (stamp[v] != id) stamp[v] = id, facesIn[v] = 0, angleIn[v] = 0.0;
        };
        // A face may not leave a boundary vertex with almost a full turn of surface around it:
        // on saddles that flattens into a fan that overlaps itself.
        auto acceptable = [&](int f) {
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t v = topo.corner[f][k];
                touch(v);
                const bool staysBoundary = facesIn[v] + 1 < topo.facesAtVertex[v];
                if (staysBoundary && angleIn[v] + topo.angle[f][k] > kMaxBoundaryAngle) return false;
            }
            return true;
        };
        auto add = [&](int f) {
            for (int k = 0; k < 3; ++k) {
                touch(topo.corner[f][k]);
                ++facesIn[topo.corner[f][k]];
                angleIn[topo.corner[f][k]] += topo.angle[f][k];
            }
            chartOf[f] = id;
            chart.push_back(f);
            normalSum += topo.smoothNormal[f] * topo.area[f];
            centroidSum += topo.centroid[f] * topo.area[f];
            areaSum += topo.area[f];
        };
        add(seed);
        if (topo.area[seed] == 0.0) continue;  // degenerate seeds stay alone
        auto cost = [&](int f) {
            const glm::dvec3 n = glm::normalize(normalSum);
            const glm::dvec3 centre = centroidSum / areaSum;
            const double radius = std::sqrt(areaSum / kPi);
            // Normal deviation dominates; distance from the chart centre keeps charts round.
            return (1.0 - glm::dot(topo.smoothNormal[f], n)) + compactness * glm::length(topo.centroid[f] - centre) / radius;
        };
        std::priority_queue<Candidate> queue;
        auto push = [&](int f) {
            for (int k = 0; k < 3; ++k) {
                const int g = topo.neighbour[f][k];
                if (g >= 0 && chartOf[g] < 0 && !topo.crease[f][k] && topo.area[g] > 0.0) queue.push({cost(g), g});
            }
        };
        push(seed);
        while (!queue.empty()) {
            Candidate c = queue.top();
            queue.pop();
            if (chartOf[c.face] >= 0) continue;
            const double now = cost(c.face);
            if (now > c.cost + 1e-9) {  // the chart changed since this entry was queued
                queue.push({now, c.face});
                continue;
            }
            if (glm::dot(topo.smoothNormal[c.face], glm::normalize(normalSum)) < coneCos || !acceptable(c.face)) continue;
            add(c.face);
            push(c.face);
        }
    }
    return charts;
}

// Region growing leaves notches (faces whose mean-normal test failed late) and slivers of a few
// faces between big charts. Notch faces move to the chart that surrounds them and small charts join
// the neighbour they share the most edges with, each within a relaxed cone; flattening still
// checks every result.
std::vector<std::vector<int>> cleanCharts(const Topology& topo, std::vector<std::vector<int>> charts,
                                          double relaxedCos, std::size_t minFaces) {
    const int tris = static_cast<int>(topo.area.size());
    std::vector<int> chartOf(tris, -1);
    std::vector<glm::dvec3> normalSum(charts.size(), glm::dvec3(0.0));
    std::vector<std::size_t> count(charts.size(), 0);
    for (std::size_t c = 0; c < charts.size(); ++c)
        for (int f : charts[c]) {
            chartOf[f] = static_cast<int>(c);
            normalSum[c] += topo.smoothNormal[f] * topo.area[f];
            ++count[c];
        }
    auto fits = [&](int f, int c) {
        const double len = glm::length(normalSum[c]);
        return len > 0.0 && glm::dot(topo.smoothNormal[f], normalSum[c] / len) >= relaxedCos;
    };
    auto move = [&](int f, int to) {
        const int from = chartOf[f];
        normalSum[from] -= topo.smoothNormal[f] * topo.area[f];
        --count[from];
        normalSum[to] += topo.smoothNormal[f] * topo.area[f];
        ++count[to];
        chartOf[f] = to;
    };
    for (int pass = 0; pass < 3; ++pass)
        for (int f = 0; f < tris; ++f) {
            int other = -1, same = 0, votes = 0;
            for (int k = 0; k < 3; ++k) {
                const int g = topo.neighbour[f][k];
                if (g < 0 || topo.crease[f][k]) continue;
                if (chartOf[g] == chartOf[f]) ++same;
                else if (other < 0 || chartOf[g] == other) other = chartOf[g], ++votes;
            }
            // A face with at most one neighbour in its own chart is a leaf: moving it cannot split the chart.
            if (votes >= 2 && same <= 1 && fits(f, other)) move(f, other);
        }
    // Smallest charts first join their best-connected compatible neighbour.
    std::vector<std::vector<int>> members(charts.size());
    for (int f = 0; f < tris; ++f) members[chartOf[f]].push_back(f);
    std::vector<std::size_t> order(charts.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return count[a] < count[b]; });
    for (std::size_t c : order) {
        if (members[c].empty() || members[c].size() >= minFaces) continue;
        std::unordered_map<int, int> shared;
        for (int f : members[c])
            for (int k = 0; k < 3; ++k) {
                const int g = topo.neighbour[f][k];
                if (g >= 0 && !topo.crease[f][k] && chartOf[g] != static_cast<int>(c)) ++shared[chartOf[g]];
            }
        int best = -1, bestShared = 0;
        for (auto [other, n] : shared) {
            if (n < bestShared || (n == bestShared && other > best)) continue;
            bool all = true;
            for (int f : members[c]) all = all && (topo.area[f] == 0.0 || fits(f, other));
            if (all) best = other, bestShared = n;
        }
        if (best < 0) continue;
        for (int f : members[c]) move(f, best);
        members[best].insert(members[best].end(), members[c].begin(), members[c].end());
        members[c].clear();
    }
    std::vector<std::vector<int>> out;
    for (auto& m : members)
        if (!m.empty()) out.push_back(std::move(m));
    return out;
}

// ---------------------------------------------------------------------------------------------
// Flattening one chart.

using Chart = UvChart;

void localVertices(const Mesh& mesh, const Topology& topo, Chart& chart) {
    std::unordered_map<std::uint32_t, int> local;
    chart.corners.resize(chart.faces.size());
    chart.vertexWeld.clear();
    chart.area = 0.0;
    for (std::size_t i = 0; i < chart.faces.size(); ++i) {
        const int f = chart.faces[i];
        chart.area += topo.area[f];
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t w = topo.weld[mesh.indices[3 * f + k]];
            auto [it, inserted] = local.emplace(w, static_cast<int>(chart.vertexWeld.size()));
            if (inserted) chart.vertexWeld.push_back(w);
            chart.corners[i][k] = it->second;
        }
    }
}

// One triangle laid out in its own plane; degenerate ones get a small right triangle so every uv
// triangle keeps a positive area.
void flattenSingle(const std::array<glm::dvec3, 3>& p, Chart& chart) {
    const glm::dvec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
    const double l1 = glm::length(e1);
    const glm::dvec3 n = glm::cross(e1, e2);
    chart.uv.assign(3, glm::dvec2(0.0));
    if (glm::length(n) <= 1e-12 * std::max(1e-30, glm::dot(e1, e1) + glm::dot(e2, e2)) || l1 == 0.0) {
        const double side = std::max({l1, glm::length(e2), 1e-6});
        chart.uv[1] = {side, 0.0};
        chart.uv[2] = {0.0, side};
        return;
    }
    const glm::dvec3 x = e1 / l1, y = glm::normalize(glm::cross(glm::normalize(n), x));
    chart.uv[1] = {l1, 0.0};
    chart.uv[2] = {glm::dot(e2, x), glm::dot(e2, y)};
}

// Least-squares conformal map (Lévy et al. 2002) with two far-apart vertices pinned.
bool flattenLscm(const Topology& topo, const std::vector<glm::dvec3>& weldedPos, Chart& chart) {
    const int n = static_cast<int>(chart.vertexWeld.size());
    const int m = static_cast<int>(chart.faces.size());
    auto pos = [&](int v) { return weldedPos[chart.vertexWeld[v]]; };
    int pinA = 0, pinB = 0;
    double best = -1.0;
    for (int v = 0; v < n; ++v)
        if (double d = glm::distance(pos(v), pos(0)); d > best) best = d, pinA = v;
    best = -1.0;
    for (int v = 0; v < n; ++v)
        if (double d = glm::distance(pos(v), pos(pinA)); d > best) best = d, pinB = v;
    if (pinA == pinB || best <= 0.0) return false;

    // Unknowns: u and v of each free vertex; pinned ones move to the right-hand side.
    std::vector<int> column(n, -1);
    int free = 0;
    for (int v = 0; v < n; ++v)
        if (v != pinA && v != pinB) column[v] = free++;
    const glm::dvec2 pinUv[2] = {{0.0, 0.0}, {best, 0.0}};
    std::vector<Eigen::Triplet<double>> triplets;
    triplets.reserve(static_cast<std::size_t>(m) * 12);
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(2 * m);
    for (int i = 0; i < m; ++i) {
        const int f = chart.faces[i];
        if (topo.area[f] <= 0.0) continue;
        const std::array<int, 3>& c = chart.corners[i];
        const glm::dvec3 p0 = pos(c[0]), p1 = pos(c[1]), p2 = pos(c[2]);
        const glm::dvec3 e1 = p1 - p0, e2 = p2 - p0;
        const glm::dvec3 x = glm::normalize(e1), y = glm::normalize(glm::cross(glm::cross(e1, e2), e1));
        const glm::dvec2 q[3] = {{0.0, 0.0}, {glm::length(e1), 0.0}, {glm::dot(e2, x), glm::dot(e2, y)}};
        const double weight = 1.0 / std::sqrt(2.0 * topo.area[f]);
        for (int k = 0; k < 3; ++k) {
            // W_k = q_{k+2} - q_{k+1} as a complex number; residual sum_k W_k (u_k + i v_k).
            const glm::dvec2 w = (q[(k + 2) % 3] - q[(k + 1) % 3]) * weight;
            const int v = c[k];
            if (column[v] >= 0) {
                triplets.emplace_back(2 * i, 2 * column[v], w.x);
                triplets.emplace_back(2 * i, 2 * column[v] + 1, -w.y);
                triplets.emplace_back(2 * i + 1, 2 * column[v], w.y);
                triplets.emplace_back(2 * i + 1, 2 * column[v] + 1, w.x);
            } else {
                const glm::dvec2 u = pinUv[v == pinA ? 0 : 1];
                rhs[2 * i] -= w.x * u.x - w.y * u.y;
                rhs[2 * i + 1] -= w.y * u.x + w.x * u.y;
            }
        }
    }
    Eigen::SparseMatrix<double> a(2 * m, 2 * free);
    a.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::SparseMatrix<double> normal = a.transpose() * a;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(normal);
    if (solver.info() != Eigen::Success) return false;
    const Eigen::VectorXd solution = solver.solve(a.transpose() * rhs);
    if (solver.info() != Eigen::Success) return false;
    chart.uv.assign(n, glm::dvec2(0.0));
    for (int v = 0; v < n; ++v) {
        if (column[v] >= 0) chart.uv[v] = {solution[2 * column[v]], solution[2 * column[v] + 1]};
        else chart.uv[v] = pinUv[v == pinA ? 0 : 1];
        if (!std::isfinite(chart.uv[v].x) || !std::isfinite(chart.uv[v].y)) return false;
    }
    return true;
}

double signedArea(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
    return 0.5 * ((b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y));
}

bool segmentsCross(const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c, const glm::dvec2& d) {
    const double d1 = signedArea(c, d, a), d2 = signedArea(c, d, b), d3 = signedArea(a, b, c),
                 d4 = signedArea(a, b, d);
    return ((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0));
}

// A vertex around which the triangles overlap in angle (a fan wound past a full turn, or two fans
// meeting at a pinch vertex that cover the same directions), or -1.
int overlappingFanVertex(const Chart& chart) {
    std::vector<std::vector<std::pair<double, double>>> wedges(chart.uv.size());  // (start angle, width)
    for (const auto& c : chart.corners)
        for (int k = 0; k < 3; ++k) {
            const glm::dvec2 v = chart.uv[c[k]];
            const glm::dvec2 a = chart.uv[c[(k + 1) % 3]] - v, b = chart.uv[c[(k + 2) % 3]] - v;
            const double start = std::atan2(a.y, a.x);
            const double width = std::atan2(a.x * b.y - a.y * b.x, glm::dot(a, b));  // positive for CCW triangles
            wedges[c[k]].emplace_back(start, width);
        }
    constexpr double eps = 1e-9;
    for (std::size_t v = 0; v < wedges.size(); ++v) {
        auto& w = wedges[v];
        if (w.size() < 2) continue;
        std::sort(w.begin(), w.end());
        for (std::size_t i = 0; i < w.size(); ++i) {
            const double nextStart = i + 1 < w.size() ? w[i + 1].first : w[0].first + 2.0 * kPi;
            if (nextStart - w[i].first < w[i].second - eps) return static_cast<int>(v);
        }
    }
    return -1;
}

// True when two boundary edges that share no vertex cross (the chart folds over itself).
bool boundarySelfIntersects(const Chart& chart) {
    std::unordered_map<std::uint64_t, int> count;
    auto key = [](int a, int b) { return (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b); };
    for (const auto& c : chart.corners)
        for (int k = 0; k < 3; ++k) ++count[key(c[k], c[(k + 1) % 3])];
    std::vector<std::pair<int, int>> edges;
    for (const auto& c : chart.corners)
        for (int k = 0; k < 3; ++k)
            if (count[key(c[k], c[(k + 1) % 3])] == 1) edges.emplace_back(c[k], c[(k + 1) % 3]);
    if (edges.size() < 4) return false;
    glm::dvec2 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
    for (const auto& uv : chart.uv) lo = glm::min(lo, uv), hi = glm::max(hi, uv);
    // Uniform grid over the chart's bounds, about one edge per cell.
    const int cells = std::max(1, static_cast<int>(std::sqrt(static_cast<double>(edges.size()))));
    const glm::dvec2 extent = glm::max(hi - lo, glm::dvec2(1e-30));
    std::vector<std::vector<int>> grid(static_cast<std::size_t>(cells) * cells);
    auto cellOf = [&](const glm::dvec2& p) {
        glm::ivec2 c = glm::ivec2((p - lo) / extent * static_cast<double>(cells));
        return glm::clamp(c, glm::ivec2(0), glm::ivec2(cells - 1));
    };
    for (std::size_t e = 0; e < edges.size(); ++e) {
        const glm::dvec2 a = chart.uv[edges[e].first], b = chart.uv[edges[e].second];
        const glm::ivec2 c0 = cellOf(glm::min(a, b)), c1 = cellOf(glm::max(a, b));
        for (int y = c0.y; y <= c1.y; ++y)
            for (int x = c0.x; x <= c1.x; ++x) grid[y * cells + x].push_back(static_cast<int>(e));
    }
    for (const auto& cell : grid)
        for (std::size_t i = 0; i < cell.size(); ++i)
            for (std::size_t j = i + 1; j < cell.size(); ++j) {
                const auto& e = edges[cell[i]];
                const auto& g = edges[cell[j]];
                if (e.first == g.first || e.first == g.second || e.second == g.first || e.second == g.second)
                    continue;
                if (segmentsCross(chart.uv[e.first], chart.uv[e.second], chart.uv[g.first], chart.uv[g.second]))
                    return true;
            }
    return false;
}

constexpr int kChartOk = -2, kChartSplit = -1;

// Scales uvs so uv area equals surface area, mirrors a reversed map, and says whether the chart is
// usable: every triangle positively oriented and not collapsed, no fold, stretch within bounds.
// Returns kChartOk, kChartSplit, or the local vertex whose fan overlaps itself.
int finishChart(const Topology& topo, const std::vector<glm::dvec3>& weldedPos, Chart& chart, double maxStretch) {
    double uvArea = 0.0;
    for (const auto& c : chart.corners) uvArea += signedArea(chart.uv[c[0]], chart.uv[c[1]], chart.uv[c[2]]);
    if (uvArea == 0.0 || !std::isfinite(uvArea)) return kChartSplit;
    if (uvArea < 0.0) {
        for (auto& uv : chart.uv) uv.x = -uv.x;
        uvArea = -uvArea;
    }
    const double scale = std::sqrt(std::max(chart.area, 1e-300) / uvArea);
    for (auto& uv : chart.uv) uv *= scale;
    if (chart.faces.size() == 1) return kChartOk;
    double weighted = 0.0;
    for (std::size_t i = 0; i < chart.faces.size(); ++i) {
        const auto& c = chart.corners[i];
        const double a = signedArea(chart.uv[c[0]], chart.uv[c[1]], chart.uv[c[2]]);
        const double surface = topo.area[chart.faces[i]];
        // Collapsed or flipped triangles (relative to their surface area) make the chart unusable.
        if (!(a > 1e-4 * surface) || a <= 0.0) return kChartSplit;
        const Stretch s = triangleStretch(weldedPos[chart.vertexWeld[c[0]]], weldedPos[chart.vertexWeld[c[1]]],
                                          weldedPos[chart.vertexWeld[c[2]]], chart.uv[c[0]], chart.uv[c[1]],
                                          chart.uv[c[2]]);
        weighted += surface * 0.5 * (s.gammaMax2 + s.gammaMin2);
    }
    if (std::sqrt(weighted / chart.area) > maxStretch) return kChartSplit;
    if (const int v = overlappingFanVertex(chart); v >= 0) return v;
    return boundarySelfIntersects(chart) ? kChartSplit : kChartOk;
}

// The connected pieces (across neighbour edges) of a set of faces.
std::vector<std::vector<int>> components(const Topology& topo, const std::vector<int>& faces) {
    std::unordered_map<int, int> label;
    for (int f : faces) label[f] = -1;
    std::vector<std::vector<int>> out;
    for (int seed : faces) {
        if (label[seed] >= 0) continue;
        const int id = static_cast<int>(out.size());
        out.emplace_back();
        std::vector<int> stack{seed};
        label[seed] = id;
        while (!stack.empty()) {
            const int f = stack.back();
            stack.pop_back();
            out[id].push_back(f);
            for (int k = 0; k < 3; ++k) {
                auto it = label.find(topo.neighbour[f][k]);
                if (it != label.end() && it->second < 0) it->second = id, stack.push_back(it->first);
            }
        }
    }
    return out;
}

// Flattens one chart; ok when finishChart accepts it.
int flattenChart(const Mesh& mesh, const Topology& topo, const std::vector<glm::dvec3>& weldedPos, Chart& chart,
                 double maxStretch) {
    localVertices(mesh, topo, chart);
    if (chart.faces.size() == 1) {
        const auto& c = chart.corners[0];
        flattenSingle({weldedPos[chart.vertexWeld[c[0]]], weldedPos[chart.vertexWeld[c[1]]],
                       weldedPos[chart.vertexWeld[c[2]]]},
                      chart);
        return finishChart(topo, weldedPos, chart, maxStretch);
    }
    if (!flattenLscm(topo, weldedPos, chart)) return kChartSplit;
    return finishChart(topo, weldedPos, chart, maxStretch);
}

// Splits a chart in two by graph distance from its two mutually farthest faces.
std::array<std::vector<int>, 2> splitChart(const Topology& topo, const std::vector<int>& faces) {
    std::unordered_map<int, int> index;
    for (std::size_t i = 0; i < faces.size(); ++i) index[faces[i]] = static_cast<int>(i);
    auto bfs = [&](std::vector<int> sources, std::vector<int>& label) {
        std::vector<int> dist(faces.size(), -1);
        std::queue<int> q;
        for (std::size_t s = 0; s < sources.size(); ++s) {
            dist[sources[s]] = 0;
            label[sources[s]] = static_cast<int>(s);
            q.push(sources[s]);
        }
        int last = sources[0];
        while (!q.empty()) {
            const int i = q.front();
            q.pop();
            last = i;
            for (int k = 0; k < 3; ++k) {
                const int g = topo.neighbour[faces[i]][k];
                if (g < 0) continue;
                auto it = index.find(g);
                if (it == index.end() || dist[it->second] >= 0) continue;
                dist[it->second] = dist[i] + 1;
                label[it->second] = label[i];
                q.push(it->second);
            }
        }
        return last;
    };
    std::vector<int> label(faces.size(), -1);
    const int a = bfs({0}, label);
    std::fill(label.begin(), label.end(), -1);
    const int b = bfs({a}, label);
    std::fill(label.begin(), label.end(), -1);
    bfs({a, b}, label);
    std::array<std::vector<int>, 2> halves;
    for (std::size_t i = 0; i < faces.size(); ++i) halves[label[i] == 1 ? 1 : 0].push_back(faces[i]);
    if (halves[1].empty()) {  // disconnected or one-face remainder: halve by order
        halves[0].assign(faces.begin(), faces.begin() + faces.size() / 2);
        halves[1].assign(faces.begin() + faces.size() / 2, faces.end());
    }
    return halves;
}

// Flattens a grown chart, cutting it until every piece is usable: an overlapping fan loses the faces
// around its vertex, anything else is halved.
void flattenRecursively(const Mesh& mesh, const Topology& topo, const std::vector<glm::dvec3>& weldedPos,
                        std::vector<int> faces, double maxStretch, std::vector<Chart>& out) {
    std::vector<std::vector<int>> pending{std::move(faces)};
    while (!pending.empty()) {
        Chart chart;
        chart.faces = std::move(pending.back());
        pending.pop_back();
        const int verdict = flattenChart(mesh, topo, weldedPos, chart, maxStretch);
        if (verdict == kChartOk) {
            out.push_back(std::move(chart));
            continue;
        }
        std::vector<int> fan, rest;
        if (verdict >= 0 && chart.faces.size() > 8) {
            for (std::size_t i = 0; i < chart.faces.size(); ++i) {
                const auto& c = chart.corners[i];
                (c[0] == verdict || c[1] == verdict || c[2] == verdict ? fan : rest).push_back(chart.faces[i]);
            }
        }
        if (!fan.empty() && !rest.empty()) {
            for (auto& piece : components(topo, rest)) pending.push_back(std::move(piece));
            for (auto& piece : components(topo, fan)) pending.push_back(std::move(piece));
            continue;
        }
        auto halves = splitChart(topo, chart.faces);
        for (auto& half : halves)
            for (auto& piece : components(topo, half)) pending.push_back(std::move(piece));
    }
}

// Small charts (left over by growing or cut off by flattening) join a neighbouring chart when the
// union still flattens cleanly.
void mergeSmallCharts(const Mesh& mesh, const Topology& topo, const std::vector<glm::dvec3>& weldedPos,
                      std::vector<Chart>& charts, double maxStretch, std::size_t smallFaces) {
    std::vector<int> chartOf(topo.area.size(), -1);
    for (std::size_t c = 0; c < charts.size(); ++c)
        for (int f : charts[c].faces) chartOf[f] = static_cast<int>(c);
    std::vector<std::size_t> order(charts.size());
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(),
                     [&](std::size_t a, std::size_t b) { return charts[a].faces.size() < charts[b].faces.size(); });
    std::vector<bool> gone(charts.size(), false);
    for (std::size_t c : order) {
        if (gone[c] || charts[c].faces.size() >= smallFaces) continue;
        std::unordered_map<int, int> shared;
        for (int f : charts[c].faces)
            for (int k = 0; k < 3; ++k) {
                const int g = topo.neighbour[f][k];
                if (g >= 0 && !topo.crease[f][k] && chartOf[g] != static_cast<int>(c)) ++shared[chartOf[g]];
            }
        std::vector<std::pair<int, int>> candidates(shared.begin(), shared.end());
        std::sort(candidates.begin(), candidates.end(),
                  [](auto& a, auto& b) { return a.second > b.second || (a.second == b.second && a.first < b.first); });
        for (std::size_t i = 0; i < candidates.size() && i < 3; ++i) {
            const int other = candidates[i].first;
            Chart merged;
            merged.faces = charts[other].faces;
            merged.faces.insert(merged.faces.end(), charts[c].faces.begin(), charts[c].faces.end());
            if (flattenChart(mesh, topo, weldedPos, merged, maxStretch) != kChartOk) continue;
            for (int f : charts[c].faces) chartOf[f] = other;
            charts[other] = std::move(merged);
            gone[c] = true;
            break;
        }
    }
    std::vector<Chart> kept;
    for (std::size_t c = 0; c < charts.size(); ++c)
        if (!gone[c]) kept.push_back(std::move(charts[c]));
    charts = std::move(kept);
}

// Rotates a chart so its minimum-area bounding rectangle is axis aligned (rotating calipers).
void alignToBoundingBox(Chart& chart) {
    std::vector<glm::dvec2> pts = chart.uv;
    std::sort(pts.begin(), pts.end(), [](auto& a, auto& b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    std::vector<glm::dvec2> hull(2 * pts.size());
    std::size_t k = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        while (k >= 2 && signedArea(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
        hull[k++] = pts[i];
    }
    for (std::size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
        while (k >= t && signedArea(hull[k - 2], hull[k - 1], pts[i]) <= 0) --k;
        hull[k++] = pts[i];
    }
    hull.resize(k > 1 ? k - 1 : k);
    double bestArea = std::numeric_limits<double>::max(), bestAngle = 0.0;
    for (std::size_t i = 0; i < hull.size(); ++i) {
        const glm::dvec2 e = hull[(i + 1) % hull.size()] - hull[i];
        if (glm::length(e) == 0.0) continue;
        const double angle = std::atan2(e.y, e.x);
        const double c = std::cos(-angle), s = std::sin(-angle);
        glm::dvec2 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        for (const auto& p : hull) {
            const glm::dvec2 r(c * p.x - s * p.y, s * p.x + c * p.y);
            lo = glm::min(lo, r), hi = glm::max(hi, r);
        }
        const double area = (hi.x - lo.x) * (hi.y - lo.y);
        if (area < bestArea) bestArea = area, bestAngle = angle;
    }
    const double c = std::cos(-bestAngle), s = std::sin(-bestAngle);
    for (auto& p : chart.uv) p = {c * p.x - s * p.y, s * p.x + c * p.y};
}

}  // namespace

std::vector<UvChart> computeCharts(const Mesh& mesh, const UnwrapOptions& options) {
    constexpr int kNormalSmoothingRounds = 3;
    constexpr std::size_t kSmallChartFaces = 24;
    const Topology topo =
        buildTopology(mesh, std::cos(options.creaseAngleDeg * kPi / 180.0), kNormalSmoothingRounds);
    std::vector<glm::dvec3> weldedPos(topo.weldedCount);
    for (std::size_t v = 0; v < mesh.vertexCount(); ++v) weldedPos[topo.weld[v]] = mesh.positions[v];

    std::vector<Chart> charts;
    const auto grown = cleanCharts(topo, growCharts(topo, std::cos(options.maxChartAngleDeg * kPi / 180.0)),
                                   std::cos(std::min(89.0, options.maxChartAngleDeg + 15.0) * kPi / 180.0),
                                   kSmallChartFaces);
    for (const auto& faces : grown) flattenRecursively(mesh, topo, weldedPos, faces, options.maxChartStretch, charts);
    mergeSmallCharts(mesh, topo, weldedPos, charts, options.maxChartStretch, kSmallChartFaces);
    for (Chart& c : charts) alignToBoundingBox(c);
    return charts;
}

}  // namespace nm::atlas
