#pragma once
// What a job's --target-error asks of the calibration (bake/calibrate.h), shared by the bake and the
// pipeline jobs.
#include "bake/calibrate.h"

namespace nm::jobs {

struct CalibrationRequest {
    double targetDegrees = 0.0;  // 0: no calibration
    double targetOcclusionRmse = 0.02;
    int points = 4096;        // high-poly surface points the error is measured at
    bool chooseRays = false;  // choose the occlusion / bent-normal ray count too
    bool sizeGiven = false;   // the map size stays as given
};

// The calibration's options: sizes 128..2048, or just `size` when it was given.
inline bake::CalibrationOptions calibrationOptions(const CalibrationRequest& request, int size) {
    bake::CalibrationOptions options;
    options.targetDegrees = request.targetDegrees;
    options.targetOcclusionRmse = request.targetOcclusionRmse;
    options.chooseRays = request.chooseRays;
    options.error.points = request.points;
    if (request.sizeGiven) options.sizes = {size};
    else options.sizes = {128, 256, 512, 1024, 2048};
    return options;
}

}  // namespace nm::jobs
