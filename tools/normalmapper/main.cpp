// normalmapper: ATI NormalMapper 3.2's command line on the nmkit baker.
//   normalmapper [-flags] lowres highres Width Height [value] [heightmap heightscale] outputname
// ATI conventions handled here (and only here): texel x samples u * (Width - 1) (not (x + 0.5) / Width),
// ATI's own welded per-vertex tangent frames, a cutoff that ignores hits facing away from the low-poly
// normal (cosine 0.1), and height maps turned into normals with a wrapping Sobel filter.
// Measured on ATI's AddedBump sample: its TGA rows decode with row 0 at the top as v = 1 (the OpenGL
// layout), R along +T (dP/du), G along +B (dP/dv), B along N, like nmkit's own maps.
// Where ATI wrote .arg files (h, H, i, y) this writes 16-bit PNG files instead.
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "bake/baker.h"
#include "core/error.h"
#include "core/mesh.h"
#include "core/path_util.h"
#include "io/image.h"
#include "io/mesh_io.h"

namespace {

const char* kUsage =
    "usage: normalmapper [-0123456789aAbBcCdDeEfFgGhHiklLmMnNoOpPqQrRtTvwXyz] lowres highres Width Height [value] "
    "[heightmap heightscale] outputname\n";

const char* kHelp =
    "  q Q      quiet / silent\n"
    "  1-9, 0   5, 10, 17, 26, 37, 50, 65, 82, 101, 122 samples per texel; k adds the 4 texel corners\n"
    "  w        world (object) space normals (default: tangent space)\n"
    "  e E g G  no dilation / 15 / 20 / 30 texels (default 10)\n"
    "  B        box filter the final map\n"
    "  c C      closest hit; first / normal closer to the low-res one if equidistant (default C)\n"
    "  f F      furthest hit\n"
    "  d D      furthest hit in front, else closest behind\n"
    "  b        normal closest to the low-res normal\n"
    "  X        only hits in front of the low-res model\n"
    "  v        [value] is the maximum distance\n"
    "  a A l L  cutoff cosine 0.4 / 0.7 / -0.1 / -0.4 (default 0.1)\n"
    "  z        no edge copy (only texels whose centre is inside a triangle)\n"
    "  r R o O  occlusion term with 69 / 149 / 261 / 581 rays into alpha\n"
    "  n N      store the bent normal (261 / 581 rays)\n"
    "  y        displacement map: disp-NAME.png, 16-bit, 0.5 + d / (2 max|d|)\n"
    "  h H i    16-bit output: a 16-bit PNG (NAME.png) instead of ATI's .arg\n"
    "  t T p P  accepted for compatibility; the ray tests are watertight and coverage is conservative\n"
    "  m M      mip chain NAME_mip1, NAME_mip2, ... down to 1x1: re-baked per level / 2x2 box filter\n";

struct Options {
    std::string flags, low, high, heightMap, output;
    int width = 0, height = 0;
    float maxDistance = INFINITY, heightScale = 1.0f;
};

bool has(const std::string& flags, char c) { return flags.find(c) != std::string::npos; }

int parseDimension(const char* text, const char* what) {
    char* end = nullptr;
    const long v = std::strtol(text, &end, 10);
    if (!end || *end || v < 1 || v > 32768) throw nm::Error(fmt::format("{} must be a whole number from 1 to 32768, got '{}'", what, text));
    return static_cast<int>(v);
}

float parseNumber(const char* text, const char* what) {
    char* end = nullptr;
    const float v = std::strtof(text, &end);
    if (!end || *end || !std::isfinite(v)) throw nm::Error(fmt::format("{} must be a number, got '{}'", what, text));
    return v;
}

Options parseArguments(int argc, char** argv) {
    Options o;
    int first = 1;
    if (argc > 1 && argv[1][0] == '-') {
        o.flags = argv[1] + 1;
        first = 2;
    }
    const std::vector<std::string> rest(argv + first, argv + argc);
    const bool distance = has(o.flags, 'v');
    const std::size_t base = 5 + (distance ? 1 : 0);
    if (rest.size() != base && rest.size() != base + 2)
        throw nm::Error(std::string("wrong number of arguments\n") + kUsage);
    o.low = rest[0];
    o.high = rest[1];
    o.width = parseDimension(rest[2].c_str(), "Width");
    o.height = parseDimension(rest[3].c_str(), "Height");
    std::size_t next = 4;
    if (distance) {
        o.maxDistance = parseNumber(rest[next++].c_str(), "the maximum distance (v)");
        if (!(o.maxDistance > 0.0f)) throw nm::Error("the maximum distance (v) must be positive");
    }
    if (rest.size() == base + 2) {
        o.heightMap = rest[next++];
        o.heightScale = parseNumber(rest[next++].c_str(), "heightscale");
    }
    o.output = rest[next];
    for (char c : o.flags)
        if (!std::strchr("0123456789aAbBcCdDeEfFgGhHiklLmMnNoOpPqQrRtTvwWXyz", c))
            throw nm::Error(fmt::format("unknown flag '{}'\n{}", c, kUsage));
    return o;
}

// ATI-style frames: per-triangle dP/du and dP/dv summed at each (welded) vertex, made orthogonal to
// the vertex normal and normalised.
void computeAtiFrames(nm::Mesh& mesh) {
    const std::size_t n = mesh.vertexCount();
    std::vector<glm::dvec3> du(n, glm::dvec3(0.0)), dv(n, glm::dvec3(0.0));
    for (std::size_t t = 0; t < mesh.triangleCount(); ++t) {
        const std::uint32_t* i = &mesh.indices[3 * t];
        const glm::dvec3 e1 = glm::dvec3(mesh.positions[i[1]] - mesh.positions[i[0]]);
        const glm::dvec3 e2 = glm::dvec3(mesh.positions[i[2]] - mesh.positions[i[0]]);
        const glm::dvec2 w1 = glm::dvec2(mesh.uvs[i[1]] - mesh.uvs[i[0]]);
        const glm::dvec2 w2 = glm::dvec2(mesh.uvs[i[2]] - mesh.uvs[i[0]]);
        const double det = w1.x * w2.y - w2.x * w1.y;
        if (!(std::abs(det) > 1e-20)) continue;
        const glm::dvec3 tu = (e1 * w2.y - e2 * w1.y) / det, tv = (e2 * w1.x - e1 * w2.x) / det;
        for (int k = 0; k < 3; ++k) {
            du[i[k]] += tu;
            dv[i[k]] += tv;
        }
    }
    mesh.tangents.resize(n);
    mesh.bitangents.resize(n);
    for (std::size_t v = 0; v < n; ++v) {
        const glm::dvec3 normal = glm::dvec3(mesh.normals[v]);
        glm::dvec3 t = du[v] - normal * glm::dot(normal, du[v]);
        glm::dvec3 b = dv[v] - normal * glm::dot(normal, dv[v]);
        const double lt = glm::length(t), lb = glm::length(b);
        t = lt > 1e-20 ? t / lt : glm::dvec3(0.0);
        b = lb > 1e-20 ? b / lb : glm::dvec3(0.0);
        const double handed = glm::dot(glm::cross(normal, t), b) < 0.0 ? -1.0 : 1.0;
        mesh.tangents[v] = glm::vec4(glm::vec3(t), static_cast<float>(handed));
        mesh.bitangents[v] = glm::vec3(b);
    }
}

// ATI's bump normals: a wrapping Sobel filter of the first stored byte (height * scale) in the file's row
// order from the bottom (row 0 = v 0), n = normalize(-dX, -dY, 1).
struct BumpMap {
    int width = 0, height = 0;
    std::vector<glm::vec3> normals;  // row 0 = v 0

    glm::vec3 at(int x, int y) const { return normals[static_cast<std::size_t>(y) * width + x]; }

    // Bilinear at u * (w - 1), v * (h - 1), wrapping outside [0, 1] as ATI does.
    glm::vec3 fetch(double u, double v) const {
        if (u < 0.0 || u > 1.0) u -= std::floor(u);
        if (v < 0.0 || v > 1.0) v -= std::floor(v);
        const double up = (width - 1) * u, vp = (height - 1) * v;
        const int x0 = static_cast<int>(std::floor(up)), y0 = static_cast<int>(std::floor(vp));
        const int x1 = std::min(width - 1, x0 + 1), y1 = std::min(height - 1, y0 + 1);
        const float fu = static_cast<float>(up - x0), fv = static_cast<float>(vp - y0);
        return (1 - fu) * (1 - fv) * at(x0, y0) + fu * (1 - fv) * at(x1, y0) + (1 - fu) * fv * at(x0, y1) +
               fu * fv * at(x1, y1);
    }
};

BumpMap bumpFromHeights(const nm::Image& image, float scale) {
    BumpMap map;
    map.width = image.width;
    map.height = image.height;
    map.normals.resize(static_cast<std::size_t>(image.width) * image.height);
    const int w = image.width, h = image.height;
    // ATI took the first byte of each pixel, which in a TGA file is blue (measured: red or green give
    // 3-5 degrees mean error on AddedBump, blue 0.44).
    const int channel = std::min(2, image.channels - 1);
    // Row r from the bottom is image row h - 1 - r.
    auto height = [&](int x, int r) {
        x = (x + w) % w;
        r = (r + h) % h;
        return image.at(x, h - 1 - r)[channel] * scale;
    };
    for (int r = 0; r < h; ++r)
        for (int x = 0; x < w; ++x) {
            const float dY = -height(x - 1, r + 1) - 2 * height(x, r + 1) - height(x + 1, r + 1) + height(x - 1, r - 1) +
                             2 * height(x, r - 1) + height(x + 1, r - 1);
            const float dX = -height(x - 1, r - 1) - 2 * height(x - 1, r) - height(x - 1, r + 1) + height(x + 1, r - 1) +
                             2 * height(x + 1, r) + height(x + 1, r + 1);
            map.normals[static_cast<std::size_t>(r) * w + x] = glm::normalize(glm::vec3(-dX, -dY, 1.0f));
        }
    return map;
}

// 3x3 box filter of the baked vectors (renormalised), clamped at the borders.
void boxFilter(nm::Image& vectors) {
    const nm::Image source = vectors;
    for (int y = 0; y < vectors.height; ++y)
        for (int x = 0; x < vectors.width; ++x) {
            glm::vec3 sum(0.0f);
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) {
                    const float* p = source.at(std::clamp(x + dx, 0, vectors.width - 1), std::clamp(y + dy, 0, vectors.height - 1));
                    sum += glm::vec3(p[0], p[1], p[2]);
                }
            const float len = glm::length(sum);
            float* out = vectors.at(x, y);
            if (len > 1e-12f)
                for (int c = 0; c < 3; ++c) out[c] = sum[c] / len;
        }
}

// One mip level down: 2x2 box filter, vectors renormalised, coverage where any source texel had it.
nm::bake::Maps halve(const nm::bake::Maps& in) {
    nm::bake::Maps out;
    out.width = std::max(1, in.width / 2);
    out.height = std::max(1, in.height / 2);
    out.coverage.assign(static_cast<std::size_t>(out.width) * out.height, 0);
    auto halveImage = [&](const nm::Image& image, bool vectors) {
        if (image.empty()) return nm::Image{};
        nm::Image result(out.width, out.height, image.channels);
        for (int y = 0; y < out.height; ++y)
            for (int x = 0; x < out.width; ++x) {
                float sum[3] = {0, 0, 0};
                int n = 0;
                for (int dy = 0; dy < 2; ++dy)
                    for (int dx = 0; dx < 2; ++dx) {
                        const int sx = std::min(in.width - 1, 2 * x + dx), sy = std::min(in.height - 1, 2 * y + dy);
                        for (int c = 0; c < image.channels; ++c) sum[c] += image.at(sx, sy)[c];
                        ++n;
                        out.coverage[static_cast<std::size_t>(y) * out.width + x] |= in.coverage[static_cast<std::size_t>(sy) * in.width + sx];
                    }
                const float len = vectors ? std::sqrt(sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]) : 0.0f;
                for (int c = 0; c < image.channels; ++c)
                    result.at(x, y)[c] = vectors ? (len > 1e-12f ? sum[c] / len : 0.0f) : sum[c] / static_cast<float>(n);
            }
        return result;
    };
    out.normals = halveImage(in.normals, true);
    out.bentNormals = halveImage(in.bentNormals, true);
    out.occlusion = halveImage(in.occlusion, false);
    return out;
}

void printProgress(double fraction) {
    std::fprintf(stderr, "\r%6.2f%%", fraction * 100.0);
    if (fraction >= 1.0) std::fputc('\n', stderr);
    std::fflush(stderr);
}

// ATI's letters as bake settings: cutoff, edge copy, space, samples, hit rules, dilation, rays.
nm::bake::BakeOptions settingsFor(const Options& o) {
    const std::string& f = o.flags;
    nm::bake::BakeOptions s;
    s.width = o.width;
    s.height = o.height;
    s.maxDistance = o.maxDistance;
    s.minNormalCosine = 0.1f;
    if (has(f, 'a')) s.minNormalCosine = 0.4f;
    if (has(f, 'A')) s.minNormalCosine = 0.7f;
    if (has(f, 'l')) s.minNormalCosine = -0.1f;
    if (has(f, 'L')) s.minNormalCosine = -0.4f;
    s.conservative = !has(f, 'z');
    s.space = has(f, 'w') || has(f, 'W') ? nm::bake::Space::Object : nm::bake::Space::Tangent;

    // Samples: ATI's centre, optional corners, and an n x n grid at (i + 1) / (n + 1) - 0.5.
    int grid = 0;
    for (int d = 1; d <= 9; ++d)
        if (has(f, static_cast<char>('0' + d))) grid = d + 1;
    if (has(f, '0')) grid = 11;
    s.sampleOffsets = {{0.0f, 0.0f}};
    if (has(f, 'k')) s.sampleOffsets.insert(s.sampleOffsets.end(), {{0.5f, 0.5f}, {0.5f, -0.5f}, {-0.5f, 0.5f}, {-0.5f, -0.5f}});
    for (int y = 0; y < grid; ++y)
        for (int x = 0; x < grid; ++x)
            s.sampleOffsets.emplace_back(static_cast<float>(x + 1) / (grid + 1) - 0.5f, static_cast<float>(y + 1) / (grid + 1) - 0.5f);

    // Hit rules; a height map switches ATI's default to plain closest.
    s.rule = nm::bake::HitRule::Closest;
    s.tieByNormal = o.heightMap.empty();
    if (has(f, 'c')) s.tieByNormal = false;
    if (has(f, 'C')) s.tieByNormal = true;
    if (has(f, 'f') || has(f, 'F')) {
        s.rule = nm::bake::HitRule::Furthest;
        s.tieByNormal = has(f, 'F');
    }
    if (has(f, 'd') || has(f, 'D')) {
        s.rule = nm::bake::HitRule::FurthestInFrontElseClosest;
        s.tieByNormal = has(f, 'D');
    }
    if (has(f, 'b')) s.rule = nm::bake::HitRule::NormalClosestToLowRes;
    s.frontOnly = has(f, 'X');

    s.dilate = has(f, 'e') ? 0 : 10;
    if (has(f, 'E')) s.dilate = 15;
    if (has(f, 'g')) s.dilate = 20;
    if (has(f, 'G')) s.dilate = 30;

    int rays = 261;
    if (has(f, 'r')) rays = 69;
    if (has(f, 'R')) rays = 149;
    if (has(f, 'o')) rays = 261;
    if (has(f, 'O') || has(f, 'N')) rays = 581;
    if (has(f, 'r') || has(f, 'R') || has(f, 'o') || has(f, 'O')) s.occlusionRays = rays;
    if (has(f, 'n') || has(f, 'N')) s.bentRays = rays;
    return s;
}

// The high-res normal bent by the height map's slopes through the high-res model's own frames.
void perturbByHeightMap(const Options& o, nm::Mesh& high, BumpMap& bump, nm::bake::BakeOptions& s) {
    if (!high.hasUvs()) nm::fail(o.high, "the high-res model has no texture coordinates for the height map");
    bump = bumpFromHeights(nm::readImage(o.heightMap), o.heightScale);
    computeAtiFrames(high);
    s.perturbHighNormal = [&high, &bump](std::uint32_t tri, const glm::vec3& b, const glm::vec3& normal) {
        const std::uint32_t* i = &high.indices[3 * tri];
        const glm::vec2 uv = b.x * high.uvs[i[0]] + b.y * high.uvs[i[1]] + b.z * high.uvs[i[2]];
        const glm::vec3 t = b.x * glm::vec3(high.tangents[i[0]]) + b.y * glm::vec3(high.tangents[i[1]]) +
                            b.z * glm::vec3(high.tangents[i[2]]);
        const glm::vec3 bn = b.x * high.bitangents[i[0]] + b.y * high.bitangents[i[1]] + b.z * high.bitangents[i[2]];
        const glm::vec3 m = bump.fetch(uv.x, uv.y);
        return m.x * t + m.y * bn + m.z * normal;
    };
}

// ATI puts texel x at u * (Width - 1): the low-res uvs moved so the core's centres land there. (A
// one-texel side keeps its uvs: ATI's rule would collapse them all onto one point.)
void placeUvsForAti(const std::vector<glm::vec2>& atiUvs, int width, int height, nm::Mesh& low) {
    const glm::vec2 size(width, height);
    const glm::vec2 span(width > 1 ? width - 1 : 1, height > 1 ? height - 1 : 1);
    const glm::vec2 shift(width > 1 ? 0.5f : 0.0f, height > 1 ? 0.5f : 0.0f);
    for (std::size_t i = 0; i < low.uvs.size(); ++i)
        low.uvs[i] = (atiUvs[i] * span + shift) / glm::vec2(width > 1 ? size.x : 1.0f, height > 1 ? size.y : 1.0f);
}

// The map and, with m / M, its mip chain down to 1x1 (re-baked per level, or 2x2 box filtered).
void bakeLevels(const Options& o, nm::Mesh& low, const nm::Mesh& high, nm::bake::BakeOptions& s) {
    const std::string& f = o.flags;
    const bool silent = has(f, 'Q'), bent = s.bentRays > 0, occlusion = s.occlusionRays > 0;
    const bool sixteen = has(f, 'h') || has(f, 'H') || has(f, 'i');
    const bool recastMips = has(f, 'm'), boxMips = has(f, 'M');
    const std::vector<glm::vec2> atiUvs = low.uvs;
    std::filesystem::path out = o.output;
    if (sixteen) out.replace_extension(".png");
    nm::bake::Stats stats;
    nm::bake::Maps maps;
    int width = o.width, height = o.height;
    for (int level = 0;; ++level) {
        if (level == 0 || recastMips) {
            placeUvsForAti(atiUvs, width, height, low);
            s.width = width;
            s.height = height;
            s.displacement = has(f, 'y') && level == 0;
            maps = nm::bake::bake(low, high, s, &stats);
            if (has(f, 'B')) boxFilter(bent ? maps.bentNormals : maps.normals);
        } else {
            maps = halve(maps);
        }
        std::filesystem::path file = out;
        if (level > 0) file.replace_filename(fmt::format("{}_mip{}{}", out.stem().string(), level, out.extension().string()));
        const nm::Image& vectors = bent ? maps.bentNormals : maps.normals;
        nm::writeImage(file, nm::bake::encodeVectors(vectors, maps.coverage, glm::vec3(0.5f), occlusion ? maps.occlusion : nm::Image{}),
                       sixteen ? nm::PixelFormat::UInt16 : nm::defaultFormatFor(file));
        if (level == 0 && s.displacement) {
            float range = 0.0f;
            std::filesystem::path disp = out;
            disp.replace_filename("disp-" + out.stem().string() + ".png");
            nm::writeImage(disp, nm::bake::encodeDisplacement(maps.displacement, &range), nm::PixelFormat::UInt16);
            if (!silent) std::printf("Wrote %s (maximum displacement %g)\n", disp.string().c_str(), static_cast<double>(range));
        }
        if (!silent && level > 0 && !recastMips)
            std::printf("Wrote %s: %dx%d (box filtered)\n", file.string().c_str(), width, height);
        else if (!silent)
            std::printf("Wrote %s: %dx%d, %llu texels, %llu samples, %llu hits, %llu misses, %.2f s\n", file.string().c_str(),
                        width, height, (unsigned long long)stats.coveredTexels, (unsigned long long)stats.samples,
                        (unsigned long long)stats.hits, (unsigned long long)stats.misses, stats.seconds);
        if (!(recastMips || boxMips) || (width == 1 && height == 1)) break;
        width = std::max(1, width / 2);
        height = std::max(1, height / 2);
    }
}

int run(int argc, char** argv) {
    if (argc < 3) {
        std::fputs(kUsage, stdout);
        std::fputs(kHelp, stdout);
        return argc < 2 ? 1 : 0;
    }
    const Options o = parseArguments(argc, argv);
    nm::Mesh low = nm::readMesh(o.low);
    nm::validate(low, o.low);
    if (!low.hasUvs()) nm::fail(o.low, "the low-res model has no texture coordinates");
    nm::Mesh high = nm::readMesh(o.high);
    nm::validate(high, o.high);
    nm::bake::BakeOptions s = settingsFor(o);
    if (s.space == nm::bake::Space::Tangent) computeAtiFrames(low);
    BumpMap bump;
    if (!o.heightMap.empty()) perturbByHeightMap(o, high, bump, s);
    const bool quiet = has(o.flags, 'q') || has(o.flags, 'Q');
    if (!quiet && isatty(fileno(stderr))) s.progress = printProgress;
    bakeLevels(o, low, high, s);
    return 0;
}

}  // namespace

int main(int argc, char** argv) {
    try {
        return run(argc, argv);
    } catch (const std::exception& e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
}
