// nmkit bake: normal, occlusion, bent-normal and displacement maps from a high-poly mesh onto the uv
// layout of a low-poly one. Maps use the OpenGL / glTF convention: uv (0,0) is the bottom-left corner
// of the image, tangent-space green is +B (+Y up), and vectors are encoded as n * 0.5 + 0.5.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <fmt/format.h>
#include <unistd.h>

#include "bake/baker.h"
#include "bake/calibrate.h"
#include "command.h"
#include "core/args.h"
#include "core/error.h"
#include "io/image.h"
#include "io/mesh_io.h"
#include "core/path_util.h"
#include "geometry/normals.h"
#include "geometry/tangent_convention.h"

namespace {

std::filesystem::path besideOutput(const std::filesystem::path& out, const std::string& suffix) {
    std::filesystem::path p = out;
    p.replace_filename(out.stem().string() + suffix + out.extension().string());
    return p;
}

nm::bake::HitRule parseRule(const std::string& text) {
    if (text == "closest") return nm::bake::HitRule::Closest;
    if (text == "furthest") return nm::bake::HitRule::Furthest;
    if (text == "front-furthest") return nm::bake::HitRule::FurthestInFrontElseClosest;
    if (text == "normal") return nm::bake::HitRule::NormalClosestToLowRes;
    throw nm::Error("--hit: expected closest, furthest, front-furthest or normal, got '" + text + "'");
}

void printProgress(double fraction) {
    static int lastPercent = -1;  // redraw only when the number changes
    const int percent = static_cast<int>(fraction * 100.0);
    if (percent == lastPercent) return;
    lastPercent = percent;
    const int width = 40, filled = static_cast<int>(fraction * width);
    std::fprintf(stderr, "\rbaking [%s%s] %3d%%", std::string(static_cast<std::size_t>(filled), '#').c_str(),
                 std::string(static_cast<std::size_t>(width - filled), ' ').c_str(), static_cast<int>(fraction * 100.0));
    if (fraction >= 1.0) std::fputc('\n', stderr);
    std::fflush(stderr);
}

int run(int argc, char** argv) {
    std::string lowPath, highPath, outPath, occlusionOut, bentOut, displacementOut, cagePath;
    int size = 0, width = 0, height = 0;
    bool json = false, sixteen = false, frontOnly = false;
    double targetError = 0.0, targetOcclusion = 0.02;
    int calibrationPoints = 4096;
    bool samplesGiven = false, occlusionAuto = false, bentAuto = false;
    std::string space = "tangent", tie = "normal";
    nm::TangentConvention tangents = nm::TangentConvention::Nmkit;
    bool tangentsAuto = true;
    nm::bake::Settings s;
    s.width = s.height = 0;

    nm::ArgParser args(argv[0],
                       "Bakes the high-poly surface into the low-poly uv layout. Maps follow the OpenGL/glTF\n"
                       "convention: uv (0,0) at the bottom left, tangent-space green = +bitangent (+Y), n*0.5+0.5.");
    args.positional("LOW", "low-poly mesh with uvs (.nmf, .obj)", &lowPath)
        .positional("HIGH", "high-poly mesh in the same space", &highPath)
        .option("--output", "OUT", "(or -o) normal map (.png, .tga, .exr); occlusion goes into its alpha unless --occlusion-out",
                [&](const std::string& v) { outPath = v; })
        .option("--size", "N", "square map size", [&](const std::string& v) { size = nm::parseInt("--size", v, 1, 32768); })
        .option("--width", "W", "map width", [&](const std::string& v) { width = nm::parseInt("--width", v, 1, 32768); })
        .option("--height", "H", "map height", [&](const std::string& v) { height = nm::parseInt("--height", v, 1, 32768); })
        .option("--space", "object|tangent", "normal space (default tangent)", [&](const std::string& v) { space = v; })
        .option("--tangents", "auto|nmkit|mikktspace",
                "tangent convention of LOW: mikktspace bakes exactly what the MikkTSpace decode (the renderer's\n"
                "MIKKTSPACE feature) reads, nmkit for nmkit's frames; frames are computed in it when LOW has none.\n"
                "auto (default): mikktspace for glTF (.gltf, .glb), else nmkit",
                [&](const std::string& v) { tangents = nm::parseTangentConvention("--tangents", v, true, &tangentsAuto); })
        .option("--samples", "N", "samples per texel (5, 10, 17, ... = centre + stratified grid)",
                [&](const std::string& v) {
                    s.samples = nm::parseInt("--samples", v, 1, 1024);
                    samplesGiven = true;
                })
        .option("--target-error", "DEG",
                "choose the cheapest map size and samples/texel (and rays given as auto) whose calibrated normal error "
                "is under DEG; --size / --width / --height / --samples given stay fixed",
                [&](const std::string& v) { targetError = nm::parseFloat("--target-error", v); })
        .option("--target-occlusion-error", "RMSE", "with --target-error: occlusion RMSE the ray count must reach (default 0.02)",
                [&](const std::string& v) { targetOcclusion = nm::parseFloat("--target-occlusion-error", v); })
        .option("--calibration-points", "N", "with --target-error: high-poly surface points the error is measured at (default 4096)",
                [&](const std::string& v) { calibrationPoints = nm::parseInt("--calibration-points", v, 64, 1 << 22); })
        .option("--occlusion", "RAYS", "ambient occlusion with RAYS cosine-weighted rays (auto: chosen by --target-error)",
                [&](const std::string& v) {
                    if (v == "auto") occlusionAuto = true;
                    else s.occlusionRays = nm::parseInt("--occlusion", v, 1, 1 << 20);
                })
        .option("--bent", "RAYS", "bent normals with RAYS rays (auto: chosen by --target-error)",
                [&](const std::string& v) {
                    if (v == "auto") bentAuto = true;
                    else s.bentRays = nm::parseInt("--bent", v, 1, 1 << 20);
                })
        .option("--occlusion-out", "FILE", "separate grey occlusion map", [&](const std::string& v) { occlusionOut = v; })
        .option("--bent-out", "FILE", "bent-normal map (default OUT_bent)", [&](const std::string& v) { bentOut = v; })
        .option("--displacement-out", "FILE", "displacement along the low-poly normal (.exr keeps distances)",
                [&](const std::string& v) { displacementOut = v; })
        .option("--extrusion", "D", "start rays D out along the normal and cast inwards (a cage)",
                [&](const std::string& v) { s.extrusion = nm::parseFloat("--extrusion", v); })
        .option("--cage", "FILE", "cage mesh, triangle for triangle like LOW: rays start on it and go inwards",
                [&](const std::string& v) { cagePath = v; })
        .option("--max-distance", "D", "ignore hits further than D",
                [&](const std::string& v) { s.maxDistance = nm::parseFloat("--max-distance", v); })
        .option("--hit", "RULE", "closest (default), furthest, front-furthest, normal",
                [&](const std::string& v) { s.rule = parseRule(v); })
        .option("--tie", "normal|front", "equidistant hits: normal closer to the low-poly one (default) or the one in front",
                [&](const std::string& v) { tie = v; })
        .flag("--front-only", "only hits in front of the low-poly surface", &frontOnly)
        .option("--dilate", "N", "gutter texels to fill past chart borders (default 10)",
                [&](const std::string& v) { s.dilate = nm::parseInt("--dilate", v, 0, 4096); })
        .option("--threads", "N", "worker threads (default: all cores)",
                [&](const std::string& v) { s.threads = nm::parseInt("--threads", v, 1, 1024); })
        .flag("--json", "print statistics as JSON on stdout", &json)
        .flag("--16bit", "16-bit PNG outputs", &sixteen);
    // The parser knows long options only; -o is the one short spelling.
    std::vector<std::string> spelled(argv, argv + argc);
    std::vector<char*> argvLong;
    for (std::string& a : spelled) {
        if (a == "-o") a = "--output";
        argvLong.push_back(a.data());
    }
    if (!args.parse(argc, argvLong.data())) return 0;

    if (outPath.empty()) throw nm::Error("nmkit bake: missing -o OUT (see --help)");
    if (size && (width || height)) throw nm::Error("nmkit bake: give --size or --width/--height, not both");
    s.width = size ? size : (width ? width : 1024);
    s.height = size ? size : (height ? height : s.width);
    if (space == "object") s.space = nm::bake::Space::Object;
    else if (space == "tangent") s.space = nm::bake::Space::Tangent;
    else throw nm::Error("--space: expected object or tangent, got '" + space + "'");
    if (tie != "normal" && tie != "front") throw nm::Error("--tie: expected normal or front, got '" + tie + "'");
    s.tieByNormal = tie == "normal";
    s.frontOnly = frontOnly;
    // Without a count (an output file alone, or auto) --target-error chooses the rays, else 261.
    if ((occlusionAuto || bentAuto) && targetError == 0.0) throw nm::Error("--occlusion / --bent auto needs --target-error");
    if (targetError != 0.0 && !occlusionOut.empty() && s.occlusionRays == 0) occlusionAuto = true;
    if (targetError != 0.0 && !bentOut.empty() && s.bentRays == 0) bentAuto = true;
    if ((occlusionAuto || bentAuto) && (s.occlusionRays > 0 || s.bentRays > 0))
        throw nm::Error("--target-error chooses one ray count for occlusion and bent normals: give both as auto or both as counts");
    if (occlusionAuto) s.occlusionRays = 261;  // placeholders until the calibration chooses
    if (bentAuto) s.bentRays = 261;
    if (!occlusionOut.empty() && s.occlusionRays == 0) s.occlusionRays = 261;
    if (!bentOut.empty() && s.bentRays == 0) s.bentRays = 261;
    if (s.bentRays > 0 && bentOut.empty()) bentOut = besideOutput(outPath, "_bent").string();
    s.displacement = !displacementOut.empty();

    nm::Mesh low = nm::readMesh(lowPath);
    nm::validate(low, lowPath);
    if (!low.hasUvs()) nm::fail(lowPath, "the low-poly mesh has no uvs to bake into");
    nm::Mesh high = nm::readMesh(highPath);
    nm::validate(high, highPath);
    // Tangent space uses the frames the mesh carries (OBJ vx) or, without any, the ones `nmkit convert`
    // would write, so renderer and baker agree by construction.
    if (tangentsAuto) tangents = nm::conventionFor(low, lowPath);
    s.tangents = tangents;
    if (s.space == nm::bake::Space::Tangent && !low.hasTangentFrames()) {
        if (!low.hasNormals()) nm::computeSmoothNormals(low);
        nm::computeTangents(low, tangents);
    }
    nm::Mesh cage;
    if (!cagePath.empty()) {
        cage = nm::readMesh(cagePath);
        nm::validate(cage, cagePath);
        if (cage.triangleCount() != low.triangleCount())
            nm::fail(cagePath, fmt::format("the cage has {} triangles and the low-poly mesh {}; they must match one to one",
                                           cage.triangleCount(), low.triangleCount()));
        s.cage = &cage;
    }
    if (isatty(fileno(stderr)) && !json) s.progress = printProgress;

    std::unique_ptr<nm::bake::PreparedHigh> prepared;
    std::optional<nm::bake::Calibration> calibration;
    const int storedLevels = nm::lowerExtension(outPath) == ".exr" ? 0 : sixteen ? 65535 : 255;
    if (targetError != 0.0) {
        prepared = std::make_unique<nm::bake::PreparedHigh>(high);
        nm::bake::CalibrationOptions options;
        options.targetDegrees = targetError;
        options.targetOcclusionRmse = targetOcclusion;
        options.chooseRays = occlusionAuto || bentAuto;
        options.error.points = calibrationPoints;
        if (size || width || height) {
            if (s.width != s.height) throw nm::Error("--target-error: the calibration knows square maps only (give --size)");
            options.sizes = {s.width};
        } else {
            options.sizes = {128, 256, 512, 1024, 2048};
        }
        if (samplesGiven) options.samples = {s.samples};
        options.error.quantisationLevels = storedLevels;
        const auto lowShared = std::shared_ptr<const nm::Mesh>(&low, [](const nm::Mesh*) {});  // the one layout
        const nm::bake::Calibration& c =
            calibration.emplace(nm::bake::calibrate(*prepared, [&](std::size_t, int) { return lowShared; }, s, options));
        if (!json) std::fputs(c.report.c_str(), stderr);
        s.width = s.height = c.chosen.size;
        s.samples = c.chosen.samples;
        if (options.chooseRays) {
            if (s.occlusionRays > 0) s.occlusionRays = c.chosenRays;
            if (s.bentRays > 0) s.bentRays = c.chosenRays;
        }
    }
    nm::bake::Stats stats;
    const nm::bake::Maps maps = prepared ? nm::bake::bake(low, *prepared, s, &stats) : nm::bake::bake(low, high, s, &stats);
    if (prepared) {
        const nm::bake::AssetError& e = *(calibration->finalCheck =
                                                nm::bake::checkFinishedAsset(*prepared, low, maps, s.space, s.tangents, storedLevels));
        if (!json)
            std::fprintf(stderr, "check: the finished map at %zu other points: mean %.3f deg, p95 %.2f deg (target %g)\n",
                         e.points, e.meanDegrees, e.p95Degrees, targetError);
    }

    auto formatFor = [&](const std::filesystem::path& p) {
        return sixteen && nm::lowerExtension(p) != ".exr" ? nm::PixelFormat::UInt16 : nm::defaultFormatFor(p);
    };
    // Background: a flat normal in tangent space, the zero vector in object space.
    const glm::vec3 background = s.space == nm::bake::Space::Tangent ? glm::vec3(0.5f, 0.5f, 1.0f) : glm::vec3(0.5f);
    const bool occlusionInAlpha = s.occlusionRays > 0 && occlusionOut.empty();
    nm::writeImage(outPath, nm::bake::encodeVectors(maps.normals, maps.coverage, background,
                                                    occlusionInAlpha ? maps.occlusion : nm::Image{}),
                   formatFor(outPath));
    if (!occlusionOut.empty()) nm::writeImage(occlusionOut, maps.occlusion, formatFor(occlusionOut));
    if (!bentOut.empty())
        nm::writeImage(bentOut, nm::bake::encodeVectors(maps.bentNormals, maps.coverage, background), formatFor(bentOut));
    float range = 0.0f;
    if (!displacementOut.empty()) {
        const bool exr = nm::lowerExtension(displacementOut) == ".exr";
        nm::writeImage(displacementOut, exr ? maps.displacement : nm::bake::encodeDisplacement(maps.displacement, &range),
                       formatFor(displacementOut));
    }
    if (json) {
        std::printf("{\"width\": %d, \"height\": %d, \"texels\": %llu, \"covered_texels\": %llu, \"dilated_texels\": %llu, "
                    "\"samples\": %llu, \"rays\": %llu, \"hits\": %llu, \"misses\": %llu, \"occlusion_rays\": %llu, "
                    "\"escaped_rays\": %llu, \"degenerate_uv_triangles\": %llu, \"degenerate_frames\": %llu, "
                    "\"tangents\": \"%s\", \"displacement_range\": %g, \"seconds\": %.4f%s}\n",
                    s.width, s.height, (unsigned long long)stats.texels, (unsigned long long)stats.coveredTexels,
                    (unsigned long long)stats.dilatedTexels, (unsigned long long)stats.samples,
                    (unsigned long long)stats.rays, (unsigned long long)stats.hits, (unsigned long long)stats.misses,
                    (unsigned long long)stats.occlusionRays, (unsigned long long)stats.escapedRays,
                    (unsigned long long)stats.degenerateUvTriangles, (unsigned long long)stats.degenerateFrames,
                    nm::tangentConventionName(s.tangents), static_cast<double>(range), stats.seconds,
                    calibration ? (", \"calibration\": " + calibration->json()).c_str() : "");
    } else {
        std::fprintf(stderr, "baked %dx%d: %llu texels covered, %llu hits, %llu misses, %.2f s\n", s.width, s.height,
                     (unsigned long long)stats.coveredTexels, (unsigned long long)stats.hits,
                     (unsigned long long)stats.misses, stats.seconds);
    }
    return 0;
}

}  // namespace

NMKIT_COMMAND("bake", "bake normal / occlusion / bent-normal / displacement maps from a high-poly mesh", run);
