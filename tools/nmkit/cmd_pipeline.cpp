// nmkit pipeline HIGH -o ASSET.gltf --triangles 4800 --size 1024 [--occlusion RAYS] [--bent] [--json]
// From a high-poly mesh to a ready asset: simplify -> unwrap -> MikkTSpace tangents -> bake (tangent-space
// normals, occlusion, bent normals) -> glTF with the maps as its material's textures.
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include "bake/baker.h"
#include "bake/calibrate.h"
#include "command.h"
#include "core/args.h"
#include "core/error.h"
#include "core/path_util.h"
#include "geometry/low_poly_candidates.h"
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

// The candidate triangle budgets for --target-error: doublings below the high-poly count.
std::vector<std::size_t> budgetsBelow(std::size_t highTriangles) {
    std::vector<std::size_t> out;
    for (std::size_t t = 500; t <= 16000 && t * 2 <= highTriangles; t *= 2) out.push_back(t);
    if (out.empty()) out.push_back(std::max<std::size_t>(4, highTriangles / 2));
    return out;
}

int run(int argc, char** argv) {
    std::string input, output;
    nm::SimplifyOptions simplify;
    simplify.targetTriangles = 4800;
    nm::UnwrapOptions unwrap;
    int occlusionRays = 0;
    bool bent = false, json = false, trianglesGiven = false, sizeGiven = false, occlusionAuto = false;
    double targetError = 0.0, targetOcclusion = 0.02;
    int calibrationPoints = 4096;
    int threads = 0;  // 0: all cores
    nm::ArgParser args(argv[0], "Simplify, unwrap, bake normal / occlusion / bent-normal maps and export glTF 2.0.");
    args.positional("HIGH", "high-poly input mesh", &input)
        .option("-o", "ASSET", "output .gltf (with .bin and PNG maps beside it) or .glb (required)",
                [&](const std::string& v) { output = v; })
        .option("--triangles", "N", "low-poly triangle budget (default 4800)",
                [&](const std::string& v) {
                    simplify.targetTriangles = static_cast<std::size_t>(nm::parseInt("--triangles", v, 4, 1 << 28));
                    trianglesGiven = true;
                })
        .option("--size", "N", "map size and atlas target (default 1024)",
                [&](const std::string& v) {
                    unwrap.size = nm::parseInt("--size", v, 16, 16384);
                    sizeGiven = true;
                })
        .option("--target-error", "DEG",
                "choose the cheapest triangle count, map size and samples/texel (and occlusion rays with --occlusion auto "
                "or --bent) whose calibrated normal error is under DEG; --triangles / --size given stay fixed",
                [&](const std::string& v) { targetError = nm::parseFloat("--target-error", v); })
        .option("--target-occlusion-error", "RMSE", "with --target-error: occlusion RMSE the ray count must reach (default 0.02)",
                [&](const std::string& v) { targetOcclusion = nm::parseFloat("--target-occlusion-error", v); })
        .option("--calibration-points", "N", "with --target-error: high-poly surface points the error is measured at (default 4096)",
                [&](const std::string& v) { calibrationPoints = nm::parseInt("--calibration-points", v, 64, 1 << 22); })
        .option("--padding", "PX", "texels between uv charts (default 4)",
                [&](const std::string& v) { unwrap.padding = nm::parseInt("--padding", v, 0, 256); })
        .option("--occlusion", "RAYS", "bake ambient occlusion with RAYS rays (auto: chosen by --target-error)",
                [&](const std::string& v) {
                    if (v == "auto") occlusionAuto = true;
                    else occlusionRays = nm::parseInt("--occlusion", v, 1, 1 << 20);
                })
        .flag("--bent", "bake bent normals too (as many rays as --occlusion, else 261 or, with --target-error, chosen)", &bent)
        .option("--threads", "N", "worker threads for every stage (default: all cores); the asset is the same for any N",
                [&](const std::string& v) { threads = nm::parseInt("--threads", v, 1, 1024); })
        .flag("--json", "print the stage timings (and the calibration) as JSON on stdout (and no progress)", &json);
    if (!args.parse(argc, argv)) return 0;
    // Simplify, unwrap and the exporters run on TBB's default arena: cap it; the bake gets settings.threads.
    std::optional<tbb::global_control> threadLimit;
    if (threads > 0) threadLimit.emplace(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    if (output.empty()) throw nm::Error(std::string(argv[0]) + ": missing -o ASSET (see --help)");
    const std::string ext = nm::lowerExtension(output);
    if (ext != ".gltf" && ext != ".glb")
        throw nm::Error(fmt::format("{}: the asset must be .gltf or .glb, got '{}'", argv[0], output));
    if (occlusionAuto && targetError == 0.0) throw nm::Error("--occlusion auto needs --target-error");
    const bool chooseRays = targetError != 0.0 && (occlusionAuto || (bent && occlusionRays == 0));
    if (occlusionAuto) occlusionRays = 261;  // a placeholder until the calibration chooses

    Stages stages(json);
    const nm::Mesh high = nm::readMesh(input);
    stages.done("read", fmt::format("{}: {} triangles", input, high.triangleCount()));

    nm::bake::Settings settings;
    settings.width = settings.height = unwrap.size;
    settings.space = nm::bake::Space::Tangent;
    settings.tangents = nm::TangentConvention::MikkTSpace;  // the exact inverse of the glTF (MikkTSpace) decode
    settings.occlusionRays = occlusionRays;
    settings.bentRays = bent ? (occlusionRays > 0 ? occlusionRays : 261) : 0;
    settings.dilate = std::max(2, unwrap.padding);
    settings.threads = threads;

    nm::LowPolyCandidates candidates(high, simplify, unwrap);
    std::shared_ptr<const nm::Mesh> lowPtr;
    std::unique_ptr<nm::bake::PreparedHigh> prepared;
    std::optional<nm::bake::Calibration> calibration;
    std::size_t budget = simplify.targetTriangles;
    if (targetError != 0.0) {
        prepared = std::make_unique<nm::bake::PreparedHigh>(high);
        nm::bake::CalibrationOptions options;
        options.targetDegrees = targetError;
        options.targetOcclusionRmse = targetOcclusion;
        options.chooseRays = chooseRays;
        options.error.points = calibrationPoints;
        options.triangles = trianglesGiven ? std::vector<std::size_t>{simplify.targetTriangles} : budgetsBelow(high.triangleCount());
        if (sizeGiven) options.sizes = {unwrap.size};
        else options.sizes = {128, 256, 512, 1024, 2048};
        const nm::bake::Calibration& c = calibration.emplace(nm::bake::calibrate(*prepared, std::ref(candidates), settings, options));
        if (!json) std::fputs(c.report.c_str(), stderr);
        lowPtr = c.chosenLow;
        unwrap.size = settings.width = settings.height = c.chosen.size;
        settings.samples = c.chosen.samples;
        if (chooseRays) {
            if (settings.occlusionRays > 0) settings.occlusionRays = c.chosenRays;
            if (settings.bentRays > 0) settings.bentRays = c.chosenRays;
        }
        budget = c.chosen.budget;
        stages.done("calibrate", fmt::format("{} candidates, chose {} triangles, {}^2, {} samples/texel{}", c.candidates.size(),
                                             c.chosen.triangles, c.chosen.size, c.chosen.samples,
                                             chooseRays ? fmt::format(", {} rays", c.chosenRays) : ""));
    }
    // With --target-error these ran inside the calibration (its time); the lines say what was kept.
    const nm::SimplifyResult& simple = candidates.simplified(budget);
    stages.done("simplify", fmt::format("{} -> {} triangles, geometric error {:.3g}", high.triangleCount(),
                                        simple.mesh.triangleCount(), simple.absoluteError));
    if (!lowPtr) {
        nm::UnwrapResult atlas = nm::unwrap(simple.mesh, unwrap);
        auto made = std::make_shared<nm::Mesh>(std::move(atlas.mesh));
        stages.done("unwrap", fmt::format("{} charts, utilisation {:.3f} at {}^2, L2 stretch {:.3f}", atlas.quality.charts,
                                          atlas.quality.utilisation, unwrap.size, atlas.quality.l2Stretch));
        nm::computeMikkTSpaceTangents(*made);
        lowPtr = made;
    } else {
        const nm::AtlasQuality q = nm::measureAtlas(*lowPtr, unwrap.size);
        stages.done("unwrap", fmt::format("{} charts, utilisation {:.3f} at {}^2, L2 stretch {:.3f}", q.charts, q.utilisation,
                                          unwrap.size, q.l2Stretch));
    }
    stages.done("tangents", fmt::format("MikkTSpace, {} vertices", lowPtr->vertexCount()));
    const nm::Mesh& low = *lowPtr;

    nm::bake::Stats stats;
    const nm::bake::Maps maps =
        prepared ? nm::bake::bake(low, *prepared, settings, &stats) : nm::bake::bake(low, high, settings, &stats);
    stages.done("bake", fmt::format("{} texels, {} hits, {} misses, {} occlusion rays", stats.coveredTexels,
                                    stats.hits, stats.misses, stats.occlusionRays));
    if (prepared) {
        // The maps are written as 8-bit PNGs.
        const nm::bake::AssetError& e = *(calibration->finalCheck = nm::bake::checkFinishedAsset(
                                              *prepared, low, maps, settings.space, settings.tangents, 255));
        stages.done("check", fmt::format("the finished asset at {} other points: mean {:.3f} deg, p95 {:.2f} deg (target {:.3g})",
                                         e.points, e.meanDegrees, e.p95Degrees, targetError));
    }

    // Map files beside the asset; the glTF refers to them by name.
    const std::filesystem::path asset(output);
    nm::GltfMaterialMaps material;
    const std::filesystem::path normalPath = beside(asset, "_normal.png");
    nm::writeImage(normalPath, nm::bake::encodeVectors(maps.normals, maps.coverage, glm::vec3(0.5f, 0.5f, 1.0f)));
    material.normalTexture = normalPath.filename().string();
    if (settings.occlusionRays > 0) {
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
    if (json) {
        std::string out = stages.json();
        if (calibration) out = "{\"stages\": " + out + ", \"calibration\": " + calibration->json() + "}";
        std::printf("%s\n", out.c_str());
    }
    return 0;
}

}  // namespace

NMKIT_COMMAND("pipeline", "high-poly mesh to a glTF asset: simplify, unwrap, bake, export", run);
