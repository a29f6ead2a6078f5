#include "jobs/bake_job.h"

#include <memory>

#include <fmt/format.h>

#include "core/error.h"
#include "core/path_util.h"
#include "geometry/normals.h"
#include "io/image.h"
#include "io/mesh_io.h"

namespace nm::jobs {
namespace {

Mesh readChecked(const std::filesystem::path& path) {
    Mesh mesh = readMesh(path);
    validate(mesh, path);
    return mesh;
}

}  // namespace

BakeReport runBake(const BakeJob& job) {
    BakeReport report;
    bake::BakeOptions& s = report.settings;
    s = job.settings;
    s.displacement = !job.displacementOut.empty();

    Mesh low = readChecked(job.low);
    if (!low.hasUvs()) fail(job.low, "the low-poly mesh has no uvs to bake into");
    const Mesh high = readChecked(job.high);
    // Tangent space uses the frames the mesh carries (OBJ vx) or, without any, the ones `nmkit convert`
    // would write, so renderer and baker agree by construction.
    s.tangents = job.tangents ? *job.tangents : conventionFor(low, job.low);
    if (s.space == bake::Space::Tangent && !low.hasTangentFrames()) {
        if (!low.hasNormals()) computeSmoothNormals(low);
        computeTangents(low, s.tangents);
    }
    Mesh cage;
    s.cage = nullptr;
    if (!job.cage.empty()) {
        cage = readChecked(job.cage);
        if (cage.triangleCount() != low.triangleCount())
            fail(job.cage, fmt::format("the cage has {} triangles and the low-poly mesh {}; they must match one to one",
                                       cage.triangleCount(), low.triangleCount()));
        s.cage = &cage;
    }

    std::unique_ptr<bake::PreparedHigh> prepared;
    const int storedLevels = lowerExtension(job.normalsOut) == ".exr" ? 0 : job.sixteenBit ? 65535 : 255;
    if (job.calibration.targetDegrees != 0.0) {
        prepared = std::make_unique<bake::PreparedHigh>(high);
        if (job.calibration.sizeGiven && s.width != s.height)
            throw Error("--target-error: the calibration knows square maps only (give --size)");
        bake::CalibrationOptions options = calibrationOptions(job.calibration, s.width);
        if (job.samplesGiven) options.samples = {s.samples};
        options.error.quantisationLevels = storedLevels;
        const auto lowShared = std::shared_ptr<const Mesh>(&low, [](const Mesh*) {});  // the one layout
        const bake::Calibration& c = report.calibration.emplace(bake::calibrate(
            *prepared, [&](std::size_t, int) { return lowShared; }, s, options));
        if (job.note) job.note(c.report);
        s.width = s.height = c.chosen.size;
        s.samples = c.chosen.samples;
        if (options.chooseRays) {
            if (s.occlusionRays > 0) s.occlusionRays = c.chosenRays;
            if (s.bentRays > 0) s.bentRays = c.chosenRays;
        }
    }
    bake::Stats& stats = report.stats;
    const bake::Maps maps = prepared ? bake::bake(low, *prepared, s, &stats) : bake::bake(low, high, s, &stats);
    if (prepared) {
        const bake::AssetError& e =
            *(report.calibration->finalCheck = bake::checkFinishedAsset(*prepared, low, maps, s.space, s.tangents, storedLevels));
        if (job.note)
            job.note(fmt::format("check: the finished map at {} other points: mean {:.3f} deg, p95 {:.2f} deg (target {:g})\n",
                                 e.points, e.meanDegrees, e.p95Degrees, job.calibration.targetDegrees));
    }

    auto formatFor = [&](const std::filesystem::path& p) {
        return job.sixteenBit && lowerExtension(p) != ".exr" ? PixelFormat::UInt16 : defaultFormatFor(p);
    };
    // Background: a flat normal in tangent space, the zero vector in object space.
    const glm::vec3 background = s.space == bake::Space::Tangent ? glm::vec3(0.5f, 0.5f, 1.0f) : glm::vec3(0.5f);
    const bool occlusionInAlpha = s.occlusionRays > 0 && job.occlusionOut.empty();
    writeImage(job.normalsOut,
               bake::encodeVectors(maps.normals, maps.coverage, background, occlusionInAlpha ? maps.occlusion : Image{}),
               formatFor(job.normalsOut));
    if (!job.occlusionOut.empty()) writeImage(job.occlusionOut, maps.occlusion, formatFor(job.occlusionOut));
    if (!job.bentOut.empty())
        writeImage(job.bentOut, bake::encodeVectors(maps.bentNormals, maps.coverage, background), formatFor(job.bentOut));
    if (!job.displacementOut.empty()) {
        const bool exr = lowerExtension(job.displacementOut) == ".exr";
        writeImage(job.displacementOut,
                   exr ? maps.displacement : bake::encodeDisplacement(maps.displacement, &report.displacementRange),
                   formatFor(job.displacementOut));
    }
    s.cage = nullptr;  // `cage` dies here
    return report;
}

}  // namespace nm::jobs
