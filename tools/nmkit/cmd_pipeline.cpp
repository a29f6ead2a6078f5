// nmkit pipeline HIGH -o ASSET.gltf --triangles 4800 --size 1024 [--occlusion RAYS] [--bent] [--json]
// From a high-poly mesh to a ready asset: simplify -> unwrap -> MikkTSpace tangents -> bake (tangent-space
// normals, occlusion, bent normals) -> glTF with the maps as its material's textures.
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "bake/baker.h"
#include "bake/calibrate.h"
#include "command.h"
#include "core/args.h"
#include "core/error.h"
#include "core/path_util.h"
#include "geometry/mikktspace_tangents.h"
#include "geometry/simplify.h"
#include "geometry/uv_atlas.h"
#include "io/gltf.h"
#include "io/image.h"
#include "io/mesh_io.h"

namespace {

class Stages {
public:
    explicit Stages(bool quiet) : quiet_(quiet) {}
    // Ends the running stage: its time is recorded and, unless quiet, a line is printed.
    void done(const std::string& name, const std::string& detail) {
        const auto now = std::chrono::steady_clock::now();
        const double seconds = std::chrono::duration<double>(now - last_).count();
        last_ = now;
        times_.emplace_back(name, seconds);
        if (!quiet_) std::fprintf(stderr, "%-9s %6.2f s  %s\n", name.c_str(), seconds, detail.c_str());
    }
    std::string json() const {
        std::string out = "{";
        double total = 0.0;
        for (const auto& [name, s] : times_) {
            out += fmt::format("\"{}\": {:.4f}, ", name, s);
            total += s;
        }
        return out + fmt::format("\"total\": {:.4f}}}", total);
    }

private:
    bool quiet_;
    std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
    std::vector<std::pair<std::string, double>> times_;
};

std::filesystem::path beside(const std::filesystem::path& asset, const std::string& suffix) {
    return asset.parent_path() / (asset.stem().string() + suffix);
}

int run(int argc, char** argv) {
    std::string input, output;
    nm::SimplifyOptions simplify;
    simplify.targetTriangles = 4800;
    nm::UnwrapOptions unwrap;
    int occlusionRays = 0;
    bool bent = false, json = false;
    double targetError = 0.0;
    nm::ArgParser args(argv[0], "Simplify, unwrap, bake normal / occlusion / bent-normal maps and export glTF 2.0.");
    args.positional("HIGH", "high-poly input mesh", &input)
        .option("-o", "ASSET", "output .gltf (with .bin and PNG maps beside it) or .glb (required)",
                [&](const std::string& v) { output = v; })
        .option("--triangles", "N", "low-poly triangle budget (default 4800)",
                [&](const std::string& v) {
                    simplify.targetTriangles = static_cast<std::size_t>(nm::parseInt("--triangles", v, 4, 1 << 28));
                })
        .option("--size", "N", "map size and atlas target (default 1024)",
                [&](const std::string& v) { unwrap.size = nm::parseInt("--size", v, 16, 16384); })
        .option("--target-error", "DEG", "samples/texel: the fewest whose calibrated mean normal error is under DEG",
                [&](const std::string& v) { targetError = nm::parseFloat("--target-error", v); })
        .option("--padding", "PX", "texels between uv charts (default 4)",
                [&](const std::string& v) { unwrap.padding = nm::parseInt("--padding", v, 0, 256); })
        .option("--occlusion", "RAYS", "bake ambient occlusion with RAYS rays",
                [&](const std::string& v) { occlusionRays = nm::parseInt("--occlusion", v, 1, 1 << 20); })
        .flag("--bent", "bake bent normals too (as many rays as --occlusion, else 261)", &bent)
        .flag("--json", "print the stage timings as JSON on stdout (and no progress)", &json);
    if (!args.parse(argc, argv)) return 0;
    if (output.empty()) throw nm::Error(std::string(argv[0]) + ": missing -o ASSET (see --help)");
    const std::string ext = nm::lowerExtension(output);
    if (ext != ".gltf" && ext != ".glb")
        throw nm::Error(fmt::format("{}: the asset must be .gltf or .glb, got '{}'", argv[0], output));

    Stages stages(json);
    const nm::Mesh high = nm::readMesh(input);
    stages.done("read", fmt::format("{}: {} triangles", input, high.triangleCount()));

    const nm::SimplifyResult simplified = nm::simplify(high, simplify);
    stages.done("simplify", fmt::format("{} -> {} triangles, geometric error {:.3g}", high.triangleCount(),
                                        simplified.mesh.triangleCount(), simplified.absoluteError));

    nm::UnwrapResult atlas = nm::unwrap(simplified.mesh, unwrap);
    stages.done("unwrap", fmt::format("{} charts, utilisation {:.3f} at {}^2, L2 stretch {:.3f}", atlas.quality.charts,
                                      atlas.quality.utilisation, unwrap.size, atlas.quality.l2Stretch));

    nm::Mesh low = std::move(atlas.mesh);
    nm::computeMikkTSpaceTangents(low);
    stages.done("tangents", fmt::format("MikkTSpace, {} vertices", low.vertexCount()));

    nm::bake::Settings settings;
    settings.width = settings.height = unwrap.size;
    settings.space = nm::bake::Space::Tangent;
    settings.tangents = nm::TangentConvention::MikkTSpace;  // the exact inverse of the glTF (MikkTSpace) decode
    settings.occlusionRays = occlusionRays;
    settings.bentRays = bent ? (occlusionRays > 0 ? occlusionRays : 261) : 0;
    settings.dilate = std::max(2, unwrap.padding);
    if (targetError != 0.0) {
        nm::bake::CalibrationOptions options;
        options.targetDegrees = targetError;
        const nm::bake::Calibration c = nm::bake::calibrateSamples(low, high, settings, options);
        if (!json) std::fputs(c.explanation.c_str(), stderr);
        settings.samples = c.chosenSamples;
        stages.done("calibrate", fmt::format("{} samples/texel for {:.3g} deg", c.chosenSamples, targetError));
    }
    nm::bake::Stats stats;
    const nm::bake::Maps maps = nm::bake::bake(low, high, settings, &stats);
    stages.done("bake", fmt::format("{} texels, {} hits, {} misses, {} occlusion rays", stats.coveredTexels,
                                    stats.hits, stats.misses, stats.occlusionRays));

    // Map files beside the asset; the glTF refers to them by name.
    const std::filesystem::path asset(output);
    nm::GltfMaterialMaps material;
    const std::filesystem::path normalPath = beside(asset, "_normal.png");
    nm::writeImage(normalPath, nm::bake::encodeVectors(maps.normals, maps.coverage, glm::vec3(0.5f, 0.5f, 1.0f)));
    material.normalTexture = normalPath.filename().string();
    if (occlusionRays > 0) {
        const std::filesystem::path occlusionPath = beside(asset, "_occlusion.png");
        nm::writeImage(occlusionPath, maps.occlusion);  // grey: glTF reads occlusion from R
        material.occlusionTexture = occlusionPath.filename().string();
    }
    if (settings.bentRays > 0)  // glTF has no bent-normal slot: the map sits beside the asset
        nm::writeImage(beside(asset, "_bent.png"),
                       nm::bake::encodeVectors(maps.bentNormals, maps.coverage, glm::vec3(0.5f, 0.5f, 1.0f)));
    stages.done("maps", normalPath.parent_path().string().empty() ? "written" : "written to " + normalPath.parent_path().string());

    nm::writeGltf(asset, low, material);
    stages.done("export", output);
    if (json) std::printf("%s\n", stages.json().c_str());
    return 0;
}

}  // namespace

NMKIT_COMMAND("pipeline", "high-poly mesh to a glTF asset: simplify, unwrap, bake, export", run);
