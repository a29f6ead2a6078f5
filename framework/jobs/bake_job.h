#pragma once
// One bake from files to files: read and check the meshes, give the low-poly its tangent frames,
// calibrate when asked, bake, encode and write every map atomically. `nmkit bake` and the demos run
// bakes through runBake (the one bake entry above bake::bake).
#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include "bake/baker.h"
#include "bake/calibrate.h"
#include "jobs/calibration_request.h"
#include "geometry/tangent_convention.h"

namespace nm::jobs {

struct BakeJob {
    std::filesystem::path low, high;
    std::filesystem::path cage;             // empty: none
    std::filesystem::path normalsOut;       // normal map; occlusion goes into its alpha unless occlusionOut
    std::filesystem::path occlusionOut;     // empty: none (or alpha)
    std::filesystem::path bentOut;          // empty: none
    std::filesystem::path displacementOut;  // empty: none
    // Map size, space, rays, hit rules, threads. settings.tangents is replaced by `tangents`, settings.cage
    // by the cage read from `cage`, settings.displacement by whether displacementOut is set.
    bake::BakeOptions settings;
    std::optional<TangentConvention> tangents;  // nullopt: the one the low-poly's frames were made in
    bool sixteenBit = false;                    // 16-bit PNG outputs

    // Calibration (calibration.targetDegrees > 0): the cheapest map size and samples/texel (and ray
    // count with chooseRays) under the target; a size or samples given stay fixed.
    CalibrationRequest calibration;
    bool samplesGiven = false;
    std::function<void(const std::string&)> note;  // the calibration's report and final check, when set
};

struct BakeReport {
    bake::Stats stats;
    bake::BakeOptions settings;         // as baked: chosen size, samples and rays; the tangent convention used
    float displacementRange = 0.0f;  // the distance 0 and 1 stand for in an 8/16-bit displacement map
    std::optional<bake::Calibration> calibration;
};

// Throws nm::Error naming the file and what is wrong; maps are written (each atomically) only after the bake.
BakeReport runBake(const BakeJob& job);

}  // namespace nm::jobs
