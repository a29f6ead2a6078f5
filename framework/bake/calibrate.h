#pragma once
// Picks the cheapest supersampling for a target normal-map error from a quick calibration on the asset
// itself: a small map whose texels each hold the sub-texel sample pattern of ONE texel of the full-size
// map (offsets scaled down), so a few thousand texels stand for a random subset of the full map at the
// full map's footprint. Each candidate sample count is compared with a high-sample reference of the same
// texels (self-convergence); the estimated error is the mean angle over the covered texels.
#include <string>
#include <vector>

#include "bake/baker.h"
#include "core/mesh.h"

namespace nm::bake {

struct CalibrationOptions {
    double targetDegrees = 1.0;
    // Candidates in increasing cost (rays per texel); ATI's stratified sizes.
    std::vector<int> candidateSamples{1, 5, 10, 17, 26, 37};
    int referenceSamples = 122;  // 11 x 11 grid + centre
    int calibrationSize = 64;    // side of the calibration map (calibrationSize^2 texels, fewer when > full size)
};

struct CalibrationPoint {
    int samples = 0;
    double meanDegrees = 0.0, p99Degrees = 0.0;
    double seconds = 0.0;  // the calibration bake of this candidate
};

struct Calibration {
    int chosenSamples = 1;
    bool reached = false;  // false: no candidate got under the target; the best one is chosen
    std::vector<CalibrationPoint> points;  // one per candidate tried, in order
    std::string explanation;               // one line per candidate plus the decision
};

// `settings` is the bake the user asked for (its width/height give the footprint); occlusion, bent
// normals and displacement are left out of the calibration bakes. Stops at the first candidate under the
// target (errors fall with the sample count), so a tighter target never picks fewer samples.
Calibration calibrateSamples(const Mesh& low, const Mesh& high, const Settings& settings,
                             const CalibrationOptions& options);

}  // namespace nm::bake
