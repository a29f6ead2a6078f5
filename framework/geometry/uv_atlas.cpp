#include "geometry/uv_atlas.h"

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

namespace nm {

namespace {

constexpr double kPi = 3.14159265358979323846;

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
// Per-triangle distortion of a uv map (Sander et al. 2001).

struct Stretch {
    double gammaMax2, gammaMin2, uvArea;  // squared singular values of d(position)/d(uv), signed uv area
};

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

// ---------------------------------------------------------------------------------------------
// Flattening one chart.

}  // namespace

struct UvChart {
    std::vector<int> faces;
    std::vector<std::uint32_t> vertexWeld;     // local vertex -> welded id
    std::vector<std::array<int, 3>> corners;   // per face, local vertex ids
    std::vector<glm::dvec2> uv;                // per local vertex, area-normalised (uv area = surface area)
    double area = 0.0;
};

namespace {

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

// ---------------------------------------------------------------------------------------------
// Packing: charts as texel masks placed first-fit into a size x size grid.

struct Grid {
    int w = 0, h = 0;
    std::vector<std::uint8_t> bits;
    std::uint8_t& at(int x, int y) { return bits[static_cast<std::size_t>(y) * w + x]; }
    std::uint8_t at(int x, int y) const { return bits[static_cast<std::size_t>(y) * w + x]; }
};

Grid rotate90(const Grid& g) {  // texel (x, y) -> (h - 1 - y, x)
    Grid r{g.h, g.w, std::vector<std::uint8_t>(g.bits.size())};
    for (int y = 0; y < g.h; ++y)
        for (int x = 0; x < g.w; ++x) r.at(g.h - 1 - y, x) = g.at(x, y);
    return r;
}

glm::dvec2 rotate90(const glm::dvec2& q, int h) { return {h - q.y, q.x}; }

// Texels touched by the triangle (closed), found per row from the triangle clipped to the row's slab.
void rasterConservative(Grid& g, const glm::dvec2& a, const glm::dvec2& b, const glm::dvec2& c) {
    const double eps = 1e-3;  // covers float rounding of the final uvs (6e-8 relative, up to 16384 texels)
    const double ymin = std::min({a.y, b.y, c.y}) - eps, ymax = std::max({a.y, b.y, c.y}) + eps;
    const int y0 = std::max(0, static_cast<int>(std::floor(ymin))), y1 = std::min(g.h - 1, static_cast<int>(std::floor(ymax)));
    const glm::dvec2 v[3] = {a, b, c};
    for (int y = y0; y <= y1; ++y) {
        const double lo = y - eps, hi = y + 1 + eps;
        double xmin = std::numeric_limits<double>::max(), xmax = -xmin;
        for (int k = 0; k < 3; ++k) {
            const glm::dvec2 p = v[k], q = v[(k + 1) % 3];
            if (p.y >= lo && p.y <= hi) xmin = std::min(xmin, p.x), xmax = std::max(xmax, p.x);
            for (double edge : {lo, hi})
                if ((p.y - edge) * (q.y - edge) < 0) {
                    const double x = p.x + (q.x - p.x) * (edge - p.y) / (q.y - p.y);
                    xmin = std::min(xmin, x), xmax = std::max(xmax, x);
                }
        }
        if (xmin > xmax) continue;
        const int x0 = std::max(0, static_cast<int>(std::floor(xmin - eps)));
        const int x1 = std::min(g.w - 1, static_cast<int>(std::floor(xmax + eps)));
        for (int x = x0; x <= x1; ++x) g.at(x, y) = 1;
    }
}

// Square dilation: out(x, y) is set when some g texel lies in [x - 2p, x] x [y - 2p, y] (so out is g
// grown by p on every side, shifted by +p). Separable, one pass per axis over contiguous rows.
Grid dilate(const Grid& g, int p) {
    const int span = 2 * p, w = g.w + span, h = g.h + span;
    constexpr int kNever = std::numeric_limits<int>::min() / 2;
    Grid wide{w, g.h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * g.h)};
    for (int y = 0; y < g.h; ++y) {
        int last = kNever;  // last set column of g in this row
        for (int x = 0; x < w; ++x) {
            if (x < g.w && g.at(x, y)) last = x;
            wide.at(x, y) = x - last <= span;
        }
    }
    Grid out{w, h, std::vector<std::uint8_t>(static_cast<std::size_t>(w) * h)};
    std::vector<int> lastRow(w, kNever);  // per column, the last set row of `wide`
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            if (y < g.h && wide.at(x, y)) lastRow[x] = y;
            out.at(x, y) = y - lastRow[x] <= span;
        }
    return out;
}

struct Run {
    int row, begin, end;  // [begin, end) in the mask's columns
};

std::vector<Run> runsOf(const Grid& g) {
    std::vector<Run> runs;
    for (int y = 0; y < g.h; ++y)
        for (int x = 0; x < g.w;) {
            if (!g.at(x, y)) {
                ++x;
                continue;
            }
            int e = x;
            while (e < g.w && g.at(e, y)) ++e;
            runs.push_back({y, x, e});
            x = e;
        }
    return runs;
}

struct Variant {
    Grid coverage;          // conservative texel coverage
    std::vector<Run> keepOut;  // coverage dilated by padding, offset by -padding
    std::vector<Run> cover;
};

// The atlas: per row, a prefix count of occupied texels and the last occupied column before each.
class Atlas {
public:
    explicit Atlas(int size) : size_(size), prefix_(size), last_(size), maxGap_(size, size) {
        for (int y = 0; y < size; ++y) {
            prefix_[y].assign(size + 1, 0);
            last_[y].assign(size + 1, -1);
        }
        occupied_.assign(static_cast<std::size_t>(size) * size, 0);
    }

    // Lowest-then-leftmost position of the coverage origin at which the keep-out runs meet nothing,
    // with coverage inside [margin, size - margin); rows above maxY are not searched.
    bool firstFit(const Variant& v, int padding, int margin, int maxY, int& outX, int& outY) const {
        const int w = v.coverage.w, h = v.coverage.h;
        const int yEnd = std::min(maxY, size_ - margin - h);
        const std::size_t runs = v.keepOut.size();
        std::size_t hint = 0;  // the run that failed last fails again most of the time: test it first
        std::size_t rowHint = 0;
        for (int y = margin; y <= yEnd; ++y) {
            // Rows whose widest free gap is narrower than a run cannot host the chart at any x.
            bool rowPossible = true;
            for (std::size_t j = 0; j < runs && rowPossible; ++j) {
                const std::size_t k = j == 0 ? rowHint : (j <= rowHint ? j - 1 : j);
                const Run& r = v.keepOut[k];
                const int row = y - padding + r.row;
                if (row < 0 || row >= size_) continue;
                // A keep-out run may hang over the atlas border by padding - margin on either side.
                const int needed = r.end - r.begin - 2 * std::max(0, padding - margin);
                if (maxGap_[row] < needed) rowPossible = false, rowHint = k;
            }
            if (!rowPossible) continue;
            int x = margin;
            while (x <= size_ - margin - w) {
                int next = -1;
                for (std::size_t j = 0; j < runs; ++j) {
                    const std::size_t k = j == 0 ? hint : (j <= hint ? j - 1 : j);
                    const Run& r = v.keepOut[k];
                    const int row = y - padding + r.row;
                    if (row < 0 || row >= size_) continue;
                    const int lo = std::max(0, x - padding + r.begin), hi = std::min(size_, x - padding + r.end);
                    if (lo >= hi || prefix_[row][hi] == prefix_[row][lo]) continue;
                    next = last_[row][hi] + 1 - r.begin + padding;
                    hint = k;
                    break;
                }
                if (next < 0) {
                    outX = x, outY = y;
                    return true;
                }
                x = std::max(x + 1, next);
            }
        }
        return false;
    }

    void place(const Variant& v, int x, int y) {
        for (const Run& r : v.cover)
            for (int c = r.begin; c < r.end; ++c) occupied_[static_cast<std::size_t>(y + r.row) * size_ + x + c] = 1;
        for (int row = y; row < y + v.coverage.h; ++row) {
            const std::uint8_t* line = &occupied_[static_cast<std::size_t>(row) * size_];
            int gap = 0, widest = 0;
            for (int c = 0; c < size_; ++c) {
                prefix_[row][c + 1] = prefix_[row][c] + line[c];
                last_[row][c + 1] = line[c] ? c : last_[row][c];
                gap = line[c] ? 0 : gap + 1;
                widest = std::max(widest, gap);
            }
            maxGap_[row] = widest;
        }
    }

private:
    int size_;
    std::vector<std::vector<int>> prefix_, last_;
    std::vector<int> maxGap_;  // widest run of free texels per row
    std::vector<std::uint8_t> occupied_;
};

struct Placement {
    int rotation = 0, x = 0, y = 0;
    double scale = 0.0;      // texels per surface unit for this chart
    glm::dvec2 offset{0.0};  // chart uv * scale + offset = unrotated mask coordinates
    int w0 = 0, h0 = 0;      // unrotated mask size
};

// Packs every chart at `scale` texels per surface unit; false when one does not fit.
bool pack(const std::vector<Chart>& charts, double scale, int size, int padding, std::vector<Placement>& out) {
    const int margin = (padding + 1) / 2;
    std::vector<std::array<Variant, 4>> variants(charts.size());
    std::vector<Placement> placements(charts.size());
    std::vector<std::size_t> order(charts.size());
    std::vector<double> keepOutArea(charts.size());
    for (std::size_t i = 0; i < charts.size(); ++i) {
        const Chart& chart = charts[i];
        Placement& p = placements[i];
        glm::dvec2 lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
        for (const auto& uv : chart.uv) lo = glm::min(lo, uv), hi = glm::max(hi, uv);
        // Charts of (nearly) degenerate faces still get a texel, so their uv triangles keep an area.
        const double extent = std::max(hi.x - lo.x, hi.y - lo.y);
        p.scale = extent * scale < 1.0 && extent > 0.0 ? 1.0 / extent : scale;
        lo *= p.scale, hi *= p.scale;
        const int w = static_cast<int>(std::ceil(hi.x - lo.x + 1e-3)), h = static_cast<int>(std::ceil(hi.y - lo.y + 1e-3));
        if (w > size - 2 * margin || h > size - 2 * margin) return false;
        p.w0 = std::max(w, 1), p.h0 = std::max(h, 1);
        p.offset = -lo + 0.5 * (glm::dvec2(p.w0, p.h0) - (hi - lo));
        Grid g{p.w0, p.h0, std::vector<std::uint8_t>(static_cast<std::size_t>(p.w0) * p.h0)};
        for (const auto& c : chart.corners)
            rasterConservative(g, chart.uv[c[0]] * p.scale + p.offset, chart.uv[c[1]] * p.scale + p.offset,
                               chart.uv[c[2]] * p.scale + p.offset);
        // The square dilation commutes with the quarter turns: dilate once.
        Grid keepOut = dilate(g, padding);
        for (int r = 0; r < 4; ++r) {
            if (r > 0) g = rotate90(g), keepOut = rotate90(keepOut);
            variants[i][r].cover = runsOf(g);
            variants[i][r].keepOut = runsOf(keepOut);
            variants[i][r].coverage = g;
        }
        keepOutArea[i] = static_cast<double>(p.w0 + 2 * padding) * (p.h0 + 2 * padding);
        order[i] = i;
    }
    std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return keepOutArea[a] > keepOutArea[b]; });
    Atlas atlas(size);
    for (std::size_t i : order) {
        int bestTop = std::numeric_limits<int>::max(), bestX = 0, bestY = 0, bestR = -1;
        for (int r = 0; r < 4; ++r) {
            const Variant& v = variants[i][r];
            int x, y;
            const int maxY = bestTop == std::numeric_limits<int>::max() ? size : bestTop - v.coverage.h;
            if (!atlas.firstFit(v, padding, margin, maxY, x, y)) continue;
            const int top = y + v.coverage.h;
            if (top < bestTop || (top == bestTop && x < bestX)) bestTop = top, bestX = x, bestY = y, bestR = r;
        }
        if (bestR < 0) return false;
        atlas.place(variants[i][bestR], bestX, bestY);
        placements[i].rotation = bestR, placements[i].x = bestX, placements[i].y = bestY;
    }
    out = std::move(placements);
    return true;
}

// ---------------------------------------------------------------------------------------------


}  // namespace

AtlasQuality measureAtlas(const Mesh& mesh, int size) {
    AtlasQuality q;
    if (!mesh.hasUvs() || mesh.triangleCount() == 0) return q;
    UnionFind uf(mesh.vertexCount());
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        uf.join(mesh.indices[3 * t], mesh.indices[3 * t + 1]);
        uf.join(mesh.indices[3 * t], mesh.indices[3 * t + 2]);
    }
    std::vector<std::uint8_t> root(mesh.vertexCount(), 0);
    for (std::uint32_t i : mesh.indices) root[uf.find(i)] = 1;
    q.charts = static_cast<std::size_t>(std::count(root.begin(), root.end(), 1));

    std::vector<std::uint8_t> covered(static_cast<std::size_t>(size) * size, 0);
    double surface = 0.0, uvTotal = 0.0, l2 = 0.0, angle = 0.0;
    std::vector<double> uvAreas(mesh.triangleCount()), surfaceAreas(mesh.triangleCount());
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* i = &mesh.indices[3 * t];
        const glm::dvec2 uv[3] = {glm::dvec2(mesh.uvs[i[0]]) * double(size), glm::dvec2(mesh.uvs[i[1]]) * double(size),
                                  glm::dvec2(mesh.uvs[i[2]]) * double(size)};
        // Texel centres inside the triangle (either orientation), as a baker would fill them.
        const double a2 = (uv[1].x - uv[0].x) * (uv[2].y - uv[0].y) - (uv[2].x - uv[0].x) * (uv[1].y - uv[0].y);
        if (a2 != 0.0) {
            const int x0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].x, uv[1].x, uv[2].x}))));
            const int x1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({uv[0].x, uv[1].x, uv[2].x}))));
            const int y0 = std::max(0, static_cast<int>(std::floor(std::min({uv[0].y, uv[1].y, uv[2].y}))));
            const int y1 = std::min(size - 1, static_cast<int>(std::ceil(std::max({uv[0].y, uv[1].y, uv[2].y}))));
            for (int y = y0; y <= y1; ++y)
                for (int x = x0; x <= x1; ++x) {
                    const glm::dvec2 p(x + 0.5, y + 0.5);
                    double w[3];
                    for (int k = 0; k < 3; ++k) {
                        const glm::dvec2 a = uv[(k + 1) % 3], b = uv[(k + 2) % 3];
                        w[k] = ((b.x - a.x) * (p.y - a.y) - (b.y - a.y) * (p.x - a.x)) / a2;
                    }
                    if (w[0] >= 0 && w[1] >= 0 && w[2] >= 0) covered[static_cast<std::size_t>(y) * size + x] = 1;
                }
        }
        const Stretch s = triangleStretch(mesh.positions[i[0]], mesh.positions[i[1]], mesh.positions[i[2]],
                                          glm::dvec2(mesh.uvs[i[0]]), glm::dvec2(mesh.uvs[i[1]]),
                                          glm::dvec2(mesh.uvs[i[2]]));
        const double area = 0.5 * glm::length(glm::cross(glm::dvec3(mesh.positions[i[1]] - mesh.positions[i[0]]),
                                                         glm::dvec3(mesh.positions[i[2]] - mesh.positions[i[0]])));
        surfaceAreas[t] = area;
        uvAreas[t] = std::abs(s.uvArea);
        if (area == 0.0 || s.uvArea == 0.0) continue;
        surface += area;
        uvTotal += std::abs(s.uvArea);
        l2 += area * 0.5 * (s.gammaMax2 + s.gammaMin2);
        angle += area * std::sqrt(s.gammaMax2 / std::max(s.gammaMin2, 1e-300));
    }
    q.utilisation = static_cast<double>(std::count(covered.begin(), covered.end(), 1)) / covered.size();
    if (surface > 0.0 && uvTotal > 0.0) {
        q.l2Stretch = std::sqrt(l2 / surface) * std::sqrt(uvTotal / surface);
        q.angleDistortion = angle / surface;
        double areaDist = 0.0;
        for (std::size_t t = 0; t < mesh.triangleCount(); ++t)
            if (surfaceAreas[t] > 0.0 && uvAreas[t] > 0.0)
                areaDist += surfaceAreas[t] * std::abs(std::log((uvAreas[t] / uvTotal) / (surfaceAreas[t] / surface)));
        q.areaDistortion = areaDist / surface;
    }
    return q;
}

std::size_t UvCharts::count() const { return charts ? charts->size() : 0; }

namespace {

void validatePacking(const UnwrapOptions& options) {
    if (options.size < 16 || options.size > 16384)
        throw Error(fmt::format("unwrap: size {} is outside 16..16384", options.size));
    if (options.padding < 0 || options.padding > options.size / 8)
        throw Error(fmt::format("unwrap: padding {} is outside 0..{}", options.padding, options.size / 8));
}

std::vector<Chart> chartAndFlatten(const Mesh& mesh, const UnwrapOptions& options) {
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

UnwrapResult packFlattened(const Mesh& mesh, const std::vector<Chart>& charts, const UnwrapOptions& options) {
    // Largest uniform texel density at which everything still packs (bisection on the fill).
    double surface = 0.0;
    for (const Chart& c : charts) surface += c.area;
    const double fullScale = options.size / std::sqrt(surface);
    std::vector<Placement> placements, trial;
    auto packAt = [&](double fill) {
        return pack(charts, fullScale * std::sqrt(fill), options.size, options.padding, trial);
    };
    double lo = 0.0, hi = 1.0;
    for (double fill = 0.9; fill > 1e-5; fill *= 0.7) {
        if (packAt(fill)) {
            lo = fill;
            placements = trial;
            break;
        }
        hi = fill;
    }
    if (placements.empty())
        throw Error(fmt::format("unwrap: the {} charts do not fit at {}^2 with padding {}", charts.size(),
                                options.size, options.padding));
    while (hi - lo > 0.004) {
        const double mid = 0.5 * (lo + hi);
        if (packAt(mid)) {
            lo = mid;
            placements = trial;
        } else {
            hi = mid;
        }
    }
    // Greedy packing is not monotonic in the scale: a slightly larger fill can still fit.
    for (double step : {0.01, 0.02, 0.03})
        if (packAt(lo + step)) {
            lo += step;
            placements = trial;
        }

    // One output vertex per (chart, input vertex); triangles keep their order.
    UnwrapResult result;
    result.chartOfTriangle.resize(mesh.triangleCount());
    Mesh& out = result.mesh;
    out.indices.resize(mesh.indices.size());
    for (std::size_t ci = 0; ci < charts.size(); ++ci) {
        const Chart& chart = charts[ci];
        const Placement& p = placements[ci];
        std::unordered_map<std::uint32_t, std::uint32_t> made;
        for (std::size_t i = 0; i < chart.faces.size(); ++i) {
            const int f = chart.faces[i];
            result.chartOfTriangle[f] = static_cast<std::uint32_t>(ci);
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t source = mesh.indices[3 * f + k];
                auto [it, inserted] = made.emplace(source, static_cast<std::uint32_t>(out.positions.size()));
                if (inserted) {
                    glm::dvec2 q = chart.uv[chart.corners[i][k]] * p.scale + p.offset;
                    int h = p.h0, w = p.w0;
                    for (int r = 0; r < p.rotation; ++r) {
                        q = rotate90(q, h);
                        std::swap(w, h);
                    }
                    const glm::dvec2 uv = (q + glm::dvec2(p.x, p.y)) / static_cast<double>(options.size);
                    out.positions.push_back(mesh.positions[source]);
                    if (mesh.hasNormals()) out.normals.push_back(mesh.normals[source]);
                    out.uvs.push_back(glm::clamp(glm::vec2(uv), glm::vec2(0.0f), glm::vec2(1.0f)));
                }
                out.indices[3 * f + k] = it->second;
            }
        }
    }
    validate(out, "unwrap output");
    result.quality = measureAtlas(out, options.size);
    result.quality.charts = charts.size();
    return result;
}

}  // namespace

UvCharts chartMesh(const Mesh& mesh, const UnwrapOptions& options) {
    validate(mesh, "unwrap input");
    UvCharts out;
    out.mesh = mesh;
    out.charts = std::make_shared<const std::vector<UvChart>>(chartAndFlatten(mesh, options));
    return out;
}

UnwrapResult packCharts(const UvCharts& charts, const UnwrapOptions& options) {
    validatePacking(options);
    if (!charts.charts) throw Error("unwrap: packCharts needs charts from chartMesh");
    return packFlattened(charts.mesh, *charts.charts, options);
}

UnwrapResult unwrap(const Mesh& mesh, const UnwrapOptions& options) {
    validate(mesh, "unwrap input");
    validatePacking(options);
    return packFlattened(mesh, chartAndFlatten(mesh, options), options);
}

}  // namespace nm
