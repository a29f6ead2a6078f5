// nmkit unwrap MESH -o OUT --size 1024 [--padding PX] [--layout PNG]
#include <chrono>
#include <cstdio>

#include "command.h"
#include "core/args.h"
#include "core/error.h"
#include "geometry/uv_atlas.h"
#include "io/image.h"
#include "io/mesh_io.h"

namespace {

// Charts filled in distinct colours on black, v = 0 at the bottom row as everywhere in nmkit.
nm::Image layoutImage(const nm::UnwrapResult& r, int size) {
    nm::Image img(size, size, 3, 0.0f);
    const nm::Mesh& m = r.mesh;
    for (std::size_t t = 0; t < m.triangleCount(); ++t) {
        const std::uint32_t c = r.chartOfTriangle[t] * 2654435761u;
        const float colour[3] = {0.3f + 0.7f * ((c >> 8) & 255) / 255.0f, 0.3f + 0.7f * ((c >> 16) & 255) / 255.0f,
                                 0.3f + 0.7f * ((c >> 24) & 255) / 255.0f};
        glm::vec2 p[3];
        for (int k = 0; k < 3; ++k) p[k] = m.uvs[m.indices[3 * t + k]] * static_cast<float>(size);
        const float area = (p[1].x - p[0].x) * (p[2].y - p[0].y) - (p[2].x - p[0].x) * (p[1].y - p[0].y);
        if (area == 0.0f) continue;
        const int x0 = std::max(0, static_cast<int>(std::min({p[0].x, p[1].x, p[2].x})));
        const int x1 = std::min(size - 1, static_cast<int>(std::max({p[0].x, p[1].x, p[2].x})));
        const int y0 = std::max(0, static_cast<int>(std::min({p[0].y, p[1].y, p[2].y})));
        const int y1 = std::min(size - 1, static_cast<int>(std::max({p[0].y, p[1].y, p[2].y})));
        for (int y = y0; y <= y1; ++y)
            for (int x = x0; x <= x1; ++x) {
                const glm::vec2 s(x + 0.5f, y + 0.5f);
                bool inside = true;
                for (int k = 0; k < 3 && inside; ++k) {
                    const glm::vec2 a = p[k], b = p[(k + 1) % 3];
                    inside = ((b.x - a.x) * (s.y - a.y) - (b.y - a.y) * (s.x - a.x)) * area >= 0.0f;
                }
                if (!inside) continue;
                float* texel = img.at(x, size - 1 - y);
                for (int ch = 0; ch < 3; ++ch) texel[ch] = colour[ch];
            }
    }
    return img;
}

int run(int argc, char** argv) {
    std::string input, output, layout;
    nm::UnwrapOptions options;
    nm::ArgParser args(argv[0], "Cut a mesh into charts, flatten them (LSCM) and pack them into [0,1]^2.");
    args.positional("MESH", "input mesh", &input)
        .option("-o", "OUT", "output mesh with uvs (required)", [&](const std::string& v) { output = v; })
        .option("--size", "N", "texture size the packing and gutters are made for (default 1024)",
                [&](const std::string& v) { options.size = nm::parseInt("--size", v, 16, 16384); })
        .option("--padding", "PX", "empty texels between charts (default 4)",
                [&](const std::string& v) { options.padding = nm::parseInt("--padding", v, 0, 256); })
        .option("--chart-angle", "DEG", "largest normal deviation inside a chart (default 50)",
                [&](const std::string& v) { options.maxChartAngleDeg = nm::parseFloat("--chart-angle", v); })
        .option("--layout", "PNG", "also write the chart layout as an image",
                [&](const std::string& v) { layout = v; });
    if (!args.parse(argc, argv)) return 0;
    if (output.empty()) throw nm::Error(std::string(argv[0]) + ": missing -o OUT (see --help)");

    const nm::Mesh mesh = nm::readMesh(input);
    const auto start = std::chrono::steady_clock::now();
    const nm::UnwrapResult r = nm::unwrap(mesh, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    nm::writeMesh(output, r.mesh);
    if (!layout.empty()) nm::writeImage(layout, layoutImage(r, options.size));
    std::printf("%zu triangles, %zu charts; utilisation %.3f at %d^2 (padding %d); L2 stretch %.3f, angle "
                "distortion %.3f, area distortion %.3f; %.2f s\n",
                r.mesh.triangleCount(), r.quality.charts, r.quality.utilisation, options.size, options.padding,
                r.quality.l2Stretch, r.quality.angleDistortion, r.quality.areaDistortion, seconds);
    return 0;
}

}  // namespace

NMKIT_COMMAND("unwrap", "make a uv atlas: charts, LSCM flattening, packing with gutters", run);
