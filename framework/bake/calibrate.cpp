#include "bake/calibrate.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "bake/sampling.h"
#include "core/error.h"

namespace nm::bake {
namespace {

// The calibration bake: a small map with the full map's per-texel footprint.
Maps bakeFootprint(const Mesh& low, const Mesh& high, const Settings& base, int side, int samples, double* seconds) {
    Settings s = base;
    s.width = s.height = side;
    s.occlusionRays = s.bentRays = 0;
    s.displacement = false;
    s.dilate = 0;
    s.progress = nullptr;
    const glm::vec2 scale(static_cast<float>(side) / static_cast<float>(base.width),
                          static_cast<float>(side) / static_cast<float>(base.height));
    s.sampleOffsets.clear();
    for (const glm::vec2& p : texelSamplePattern(samples)) s.sampleOffsets.push_back(p * scale);
    Stats stats;
    Maps maps = bake(low, high, s, &stats);
    if (seconds) *seconds = stats.seconds;
    return maps;
}

double angleDegrees(const float* a, const float* b) {
    const double dot = static_cast<double>(a[0]) * b[0] + static_cast<double>(a[1]) * b[1] + static_cast<double>(a[2]) * b[2];
    const double la = std::sqrt(double(a[0]) * a[0] + double(a[1]) * a[1] + double(a[2]) * a[2]);
    const double lb = std::sqrt(double(b[0]) * b[0] + double(b[1]) * b[1] + double(b[2]) * b[2]);
    if (la == 0.0 || lb == 0.0) return 0.0;
    return std::acos(std::clamp(dot / (la * lb), -1.0, 1.0)) * 57.29577951308232;
}

}  // namespace

Calibration calibrateSamples(const Mesh& low, const Mesh& high, const Settings& settings,
                             const CalibrationOptions& options) {
    if (!(options.targetDegrees > 0.0)) throw Error(fmt::format("--target-error: {} degrees is not positive", options.targetDegrees));
    if (options.candidateSamples.empty()) throw Error("calibration: no candidate sample counts");
    const int side = std::max(1, std::min({options.calibrationSize, settings.width, settings.height}));
    const Maps reference = bakeFootprint(low, high, settings, side, options.referenceSamples, nullptr);

    Calibration result;
    result.explanation = fmt::format(
        "calibration: {}x{} texels with the footprint of a {}x{} map, each candidate against a {}-sample reference\n",
        side, side, settings.width, settings.height, options.referenceSamples);
    double bestError = INFINITY;
    for (int samples : options.candidateSamples) {
        CalibrationPoint point;
        point.samples = samples;
        const Maps maps = bakeFootprint(low, high, settings, side, samples, &point.seconds);
        std::vector<double> errors;
        for (std::size_t i = 0; i < maps.coverage.size(); ++i) {
            if (maps.coverage[i] != 1 || reference.coverage[i] != 1) continue;
            errors.push_back(angleDegrees(&maps.normals.pixels[3 * i], &reference.normals.pixels[3 * i]));
        }
        if (errors.empty()) throw Error("calibration: the low-poly uv layout covers no texel of the calibration map");
        std::sort(errors.begin(), errors.end());
        for (double e : errors) point.meanDegrees += e;
        point.meanDegrees /= static_cast<double>(errors.size());
        point.p99Degrees = errors[std::min(errors.size() - 1, errors.size() * 99 / 100)];
        result.points.push_back(point);
        result.explanation += fmt::format("  {:>3} samples/texel: mean {:.3f} deg, p99 {:.3f} deg ({} texels)\n", samples,
                                          point.meanDegrees, point.p99Degrees, errors.size());
        if (point.meanDegrees < bestError) {
            bestError = point.meanDegrees;
            result.chosenSamples = samples;
        }
        if (point.meanDegrees < options.targetDegrees) {
            result.chosenSamples = samples;
            result.reached = true;
            break;
        }
    }
    result.explanation +=
        result.reached
            ? fmt::format("chose {} samples/texel: the fewest whose estimated mean error is under {:.3g} deg\n",
                          result.chosenSamples, options.targetDegrees)
            : fmt::format("no candidate reached {:.3g} deg; chose {} samples/texel, the lowest estimated error ({:.3f} deg)\n",
                          options.targetDegrees, result.chosenSamples, bestError);
    return result;
}

}  // namespace nm::bake
