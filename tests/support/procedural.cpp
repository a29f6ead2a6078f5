#include "support/procedural.h"

#include <cmath>
#include <map>

namespace nm::test {

namespace {
constexpr float kPi = 3.14159265358979f;
}

Mesh uvSphere(int segments, int rings, bool splitSeam) {
    Mesh m;
    const int columns = splitSeam ? segments + 1 : segments;
    for (int r = 0; r <= rings; ++r) {
        const float theta = kPi * static_cast<float>(r) / static_cast<float>(rings);
        for (int s = 0; s < columns; ++s) {
            // The seam copy uses phi = 0 exactly so its positions are bit-identical to the first column.
            const float phi = 2.0f * kPi * static_cast<float>(s % segments) / static_cast<float>(segments);
            m.positions.emplace_back(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta));
            if (r == 0 || r == rings) m.positions.back() = {0.0f, 0.0f, r == 0 ? 1.0f : -1.0f};
        }
    }
    auto at = [&](int r, int s) {
        if (!splitSeam) s %= segments;
        return static_cast<std::uint32_t>(r * columns + s);
    };
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const std::uint32_t a = at(r, s), b = at(r + 1, s), c = at(r + 1, s + 1), d = at(r, s + 1);
            if (r != 0) m.indices.insert(m.indices.end(), {a, b, d});
            if (r != rings - 1) m.indices.insert(m.indices.end(), {d, b, c});
        }
    if (!splitSeam) {
        // Pole rows hold one point repeated; merge them so the sphere is closed and manifold.
        std::map<std::tuple<float, float, float>, std::uint32_t> first;
        std::vector<std::uint32_t> remap(m.positions.size());
        for (std::uint32_t i = 0; i < m.positions.size(); ++i) {
            auto key = std::make_tuple(m.positions[i].x, m.positions[i].y, m.positions[i].z);
            remap[i] = first.emplace(key, i).first->second;
        }
        for (auto& i : m.indices) i = remap[i];
    }
    return m;
}

Mesh grid(int n, float (*height)(float x, float y)) {
    Mesh m;
    for (int y = 0; y <= n; ++y)
        for (int x = 0; x <= n; ++x) {
            const float fx = static_cast<float>(x) / static_cast<float>(n), fy = static_cast<float>(y) / static_cast<float>(n);
            m.positions.emplace_back(fx, fy, height ? height(fx, fy) : 0.0f);
        }
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const std::uint32_t a = y * (n + 1) + x, b = a + 1, c = a + n + 2, d = a + n + 1;
            m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
        }
    return m;
}

Mesh cube(int n) {
    Mesh m;
    std::map<std::tuple<int, int, int>, std::uint32_t> ids;  // lattice coordinates weld shared edges
    auto vertex = [&](int i, int j, int k) {
        auto [it, inserted] = ids.emplace(std::make_tuple(i, j, k), static_cast<std::uint32_t>(m.positions.size()));
        if (inserted)
            m.positions.emplace_back(2.0f * i / n - 1.0f, 2.0f * j / n - 1.0f, 2.0f * k / n - 1.0f);
        return it->second;
    };
    for (int axis = 0; axis < 3; ++axis)
        for (int side = 0; side < 2; ++side)
            for (int a = 0; a < n; ++a)
                for (int b = 0; b < n; ++b) {
                    std::uint32_t q[4];
                    const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
                    for (int c = 0; c < 4; ++c) {
                        int p[3];
                        p[axis] = side * n;
                        p[(axis + 1) % 3] = a + du[c];
                        p[(axis + 2) % 3] = b + dv[c];
                        q[c] = vertex(p[0], p[1], p[2]);
                    }
                    if (side == 1) m.indices.insert(m.indices.end(), {q[0], q[1], q[2], q[0], q[2], q[3]});
                    else m.indices.insert(m.indices.end(), {q[0], q[2], q[1], q[0], q[3], q[2]});
                }
    return m;
}

Mesh torus(int segments, int sides, float r) {
    Mesh m;
    for (int i = 0; i < segments; ++i)
        for (int j = 0; j < sides; ++j) {
            const float u = 2.0f * kPi * i / segments, v = 2.0f * kPi * j / sides;
            m.positions.emplace_back((1.0f + r * std::cos(v)) * std::cos(u), (1.0f + r * std::cos(v)) * std::sin(u),
                                     r * std::sin(v));
        }
    for (int i = 0; i < segments; ++i)
        for (int j = 0; j < sides; ++j) {
            auto id = [&](int a, int b) { return static_cast<std::uint32_t>((a % segments) * sides + (b % sides)); };
            const std::uint32_t a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
            m.indices.insert(m.indices.end(), {a, b, c, a, c, d});
        }
    return m;
}

}  // namespace nm::test
