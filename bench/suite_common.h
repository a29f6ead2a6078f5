#pragma once
// Shared pieces of the run-time-vs-error suite (bench/run.sh): clocks, peak memory, the analytic
// heightfield, CSV output. The suite programs print CSV on stdout and progress on stderr.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>

#include <sys/resource.h>

#include <glm/glm.hpp>

#include "core/mesh.h"

namespace suite {

// Process CPU time (all threads: the baker's TBB workers and llvmpipe's rasteriser threads).
inline double cpuSeconds() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_utime.tv_sec) + double(u.ru_stime.tv_sec) + 1e-6 * double(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

inline double wallSeconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

inline double peakRssMiB() {
    rusage u{};
    getrusage(RUSAGE_SELF, &u);
    return double(u.ru_maxrss) / 1024.0;  // kilobytes on Linux
}

struct Timer {
    double wall0 = wallSeconds(), cpu0 = cpuSeconds();
    double wall() const { return wallSeconds() - wall0; }
    double cpu() const { return cpuSeconds() - cpu0; }
};

inline bool hasFlag(int argc, char** argv, const char* flag) {
    for (int i = 1; i < argc; ++i)
        if (std::strcmp(argv[i], flag) == 0) return true;
    return false;
}

inline std::string optionValue(int argc, char** argv, const char* option, const std::string& fallback) {
    for (int i = 1; i + 1 < argc; ++i)
        if (std::strcmp(argv[i], option) == 0) return argv[i + 1];
    return fallback;
}

// A sum of sines over the unit square with waves from 1/3 down to 1/29 of the square, so a
// 256^2 texel spans a visible part of the shortest wave and supersampling matters.
struct Heightfield {
    static constexpr double kTau = 6.283185307179586;
    // (amplitude, cycles in x, cycles in y)
    static constexpr double kWaves[4][3] = {{0.030, 3, 0}, {0.020, 0, 2}, {0.004, 11, 7}, {0.002, 24, 17}};
    static double height(double x, double y) {
        double h = 0.0;
        for (const auto& w : kWaves) h += w[0] * std::sin(kTau * (w[1] * x + w[2] * y));
        return h;
    }
    static glm::dvec3 normal(double x, double y) {
        double hx = 0.0, hy = 0.0;
        for (const auto& w : kWaves) {
            const double c = w[0] * kTau * std::cos(kTau * (w[1] * x + w[2] * y));
            hx += c * w[1];
            hy += c * w[2];
        }
        return glm::normalize(glm::dvec3(-hx, -hy, 1.0));
    }
};

// cells x cells grid over [0,1]^2 at z = height, exact vertex normals, uvs = (x, y).
inline nm::Mesh heightfieldMesh(int cells) {
    nm::Mesh m;
    const std::size_t n = static_cast<std::size_t>(cells) + 1;
    m.positions.reserve(n * n);
    m.normals.reserve(n * n);
    m.uvs.reserve(n * n);
    for (int j = 0; j <= cells; ++j)
        for (int i = 0; i <= cells; ++i) {
            const double x = double(i) / cells, y = double(j) / cells;
            m.positions.emplace_back(x, y, Heightfield::height(x, y));
            m.normals.push_back(glm::vec3(Heightfield::normal(x, y)));
            m.uvs.emplace_back(x, y);
        }
    m.indices.reserve(6 * std::size_t(cells) * cells);
    for (int j = 0; j < cells; ++j)
        for (int i = 0; i < cells; ++i) {
            const auto a = static_cast<std::uint32_t>(j * (cells + 1) + i), b = a + 1, c = a + std::uint32_t(cells + 1), d = c + 1;
            m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
        }
    return m;
}

// The low-poly stand-in: the flat unit square (2 x 2 cells) at z = 0, normal +Z.
inline nm::Mesh flatSquare() {
    nm::Mesh m;
    for (int j = 0; j <= 2; ++j)
        for (int i = 0; i <= 2; ++i) {
            m.positions.emplace_back(0.5f * i, 0.5f * j, 0.0f);
            m.normals.emplace_back(0.0f, 0.0f, 1.0f);
            m.uvs.emplace_back(0.5f * i, 0.5f * j);
        }
    for (std::uint32_t j = 0; j < 2; ++j)
        for (std::uint32_t i = 0; i < 2; ++i) {
            const std::uint32_t a = j * 3 + i, b = a + 1, c = a + 3, d = c + 1;
            m.indices.insert(m.indices.end(), {a, b, d, a, d, c});
        }
    return m;
}

}  // namespace suite

#include <filesystem>
#include <fstream>

#include "core/atomic_file.h"
#include "core/error.h"

namespace suite {

inline void writeCsv(const std::filesystem::path& path, const std::string& text) {
    nm::writeAtomically(path, [&](const std::filesystem::path& tmp) {
        std::ofstream out(tmp, std::ios::binary);
        out << text;
        if (!out) throw nm::Error(tmp.string() + ": could not write");
    });
    std::fprintf(stderr, "wrote %s\n", path.string().c_str());
}

}  // namespace suite
