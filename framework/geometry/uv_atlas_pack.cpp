// The uv atlas's second stage: charts as texel masks placed first-fit into the map (uv_atlas_stages.h).
#include "geometry/uv_atlas_stages.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

namespace nm::atlas {

namespace {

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

}  // namespace

// Packs every chart at `scale` texels per surface unit; false when one does not fit.
bool packAtScale(const std::vector<UvChart>& charts, double scale, int size, int padding, std::vector<Placement>& out) {
    const int margin = (padding + 1) / 2;
    std::vector<std::array<Variant, 4>> variants(charts.size());
    std::vector<Placement> placements(charts.size());
    std::vector<std::size_t> order(charts.size());
    std::vector<double> keepOutArea(charts.size());
    for (std::size_t i = 0; i < charts.size(); ++i) {
        const UvChart& chart = charts[i];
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

}  // namespace nm::atlas
