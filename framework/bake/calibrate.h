#pragma once
// --target-error: picks the cheapest asset configuration (low-poly triangle count, map size, samples per
// texel, then occlusion rays) whose measured error stays under a target, from a quick calibration on the
// asset itself (docs/bake.md, "--target-error").
//
// The asset error: at random points p of the high-poly surface (area-weighted), the angle between the
// high-poly's interpolated normal at p and the normal the finished asset shows there. The point of the
// low-poly surface that shows p is the nearest hit of the line through p along the high-poly normal
// (both ways); there the map is sampled bilinearly (level 0, repeat wrap), quantised as the file stores
// it, renormalised and, in tangent space, turned to object space with the renderer's per-pixel frame
// (normalised interpolated N and T, B = sign(w) N x T). No low-poly surface within `maxOffset` of p (a
// silhouette or parallax gap) counts as 90 degrees.
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "bake/baker.h"
#include "core/mesh.h"

namespace nm::bake {

// Random points of the high-poly surface and where the low-poly surface shows them.
struct ErrorProbe {
    std::vector<glm::vec3> truth;  // high-poly normal at each point (unit)
    std::vector<std::int32_t> lowTriangle;  // -1: no low-poly surface within maxOffset (a gap)
    std::vector<glm::vec3> lowBarycentrics;
};

struct AssetErrorOptions {
    int points = 4096;
    std::uint32_t seed = 1;
    float maxOffset = 0.0f;  // 0: 2 % of the high-poly bounding-box diagonal
    int quantisationLevels = 255;  // 255: 8-bit files, 65535: 16-bit, 0: float (no quantisation)
};

struct AssetError {
    double meanDegrees = 0.0, p95Degrees = 0.0;
    double upperDegrees = 0.0;   // mean + 1.96 standard errors: the decision uses this
    double gapFraction = 0.0;    // points without low-poly surface within maxOffset (counted as 90 deg)
    std::size_t points = 0;
};

// `high` must have normals; random points are a function of options.seed only.
std::vector<glm::vec3> sampleSurface(const Mesh& high, int count, std::uint32_t seed, std::vector<glm::vec3>* normals);

ErrorProbe probeLowPoly(const Mesh& high, const Mesh& low, const AssetErrorOptions& options);

// The error of `low` with a full map (`maps.normals` as baked, in `space` and for the `tangents` decode).
AssetError measureAssetError(const Mesh& low, const ErrorProbe& probe, const Maps& maps, Space space,
                             TangentConvention tangents, int quantisationLevels);

struct CalibrationOptions {
    double targetDegrees = 1.0;
    // Candidates. Empty triangle list: the low-poly mesh is fixed (nmkit bake).
    std::vector<std::size_t> triangles;
    std::vector<int> sizes{256, 512, 1024, 2048};
    std::vector<int> samples{1, 5, 17};
    AssetErrorOptions error;
    // Occlusion / bent-normal rays (when settings ask for them): the fewest candidate rays whose
    // occlusion RMSE against a reference of referenceRays is under targetOcclusionRmse and whose bent
    // normals' mean angle against the reference is under targetDegrees.
    bool chooseRays = true;  // false: the ray counts in settings stay
    std::vector<int> rays{69, 149, 261, 581, 1153, 2309};
    int referenceRays = 9216;
    double targetOcclusionRmse = 0.02;
    int rayTexels = 512;
};

struct Candidate {
    std::size_t budget = 0;     // the triangle budget asked of the LowPolyMaker
    std::size_t triangles = 0;  // of the low-poly mesh it made
    int size = 0, samples = 0;
    AssetError error;
    std::uint64_t gpuBytes = 0;   // vertex + index buffers + maps with mip chains (docs/bake.md)
    std::uint64_t bakeRays = 0;   // normal rays a full bake casts (2 per sample of a covered texel)
    double seconds = 0.0;         // this candidate's calibration (shared work counted where first done)
};

struct RayCandidate {
    int rays = 0;
    double occlusionRmse = 0.0, bentMeanDegrees = 0.0;
    std::uint64_t bakeRays = 0;  // hemisphere rays of the full bake
    std::size_t texels = 0;      // texels compared with the reference
};

struct Calibration {
    Candidate chosen;
    bool reached = false;  // false: nothing got under the target; the lowest-error candidate is chosen
    std::vector<Candidate> candidates;  // evaluated, in increasing cost
    int chosenRays = 0;    // 0: no occlusion / bent normals asked for
    bool raysReached = true;
    std::vector<RayCandidate> rayCandidates;
    std::shared_ptr<const Mesh> chosenLow;
    double seconds = 0.0;
    std::string report;  // one line per candidate, then the decision
    std::optional<AssetError> finalCheck;  // checkFinishedAsset() of what was baked, when measured
    std::string json() const;
};

// The finished asset measured again at 16,384 points other than the calibration's: what the target
// promised. `quantisationLevels` as the map file stores it (see AssetErrorOptions).
AssetError checkFinishedAsset(const PreparedHigh& high, const Mesh& low, const Maps& maps, Space space,
                              TangentConvention tangents, int quantisationLevels);

// Returns the low-poly mesh (uvs and, for tangent space, tangent frames) for a triangle budget and a map
// size; the calibration asks each pair once. nmkit bake returns its one mesh for any pair.
using LowPolyMaker = std::function<std::shared_ptr<const Mesh>(std::size_t triangles, int size)>;

// `settings` is the bake asked for: space, hit rule, cage, occlusionRays / bentRays (> 0: rays are
// chosen too); its width/height/samples are replaced by the candidates'. Candidates are visited in
// increasing cost (gpuBytes, then bakeRays) and the first whose error's upper bound is under the target
// wins: the cheapest that meets it, so a tighter target never picks a cheaper configuration.
// Throws nm::Error on a non-positive target or empty candidate lists.
Calibration calibrate(const PreparedHigh& high, const LowPolyMaker& makeLow, const BakeOptions& settings,
                      const CalibrationOptions& options);

}  // namespace nm::bake
