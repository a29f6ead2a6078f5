#pragma once
// Disjoint sets over 0..n-1 with path halving. The smaller root wins a join, so the representative
// of a set does not depend on the order of joins.
#include <algorithm>
#include <cstdint>
#include <numeric>
#include <vector>

namespace nm {

struct UnionFind {
    std::vector<std::uint32_t> parent;
    explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0u); }
    std::uint32_t find(std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void join(std::uint32_t a, std::uint32_t b) {
        a = find(a), b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

}  // namespace nm
