#pragma once
// The baker: for every texel of the low-poly uv layout, find the surface point and the interpolated
// low-poly normal, cast along it both ways into the high-poly mesh, choose a hit, and store the
// high-poly normal (object space, or the low-poly tangent frame), plus optional occlusion, bent
// normals and displacement. Deterministic: the same bytes for any thread count and on every run.
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <vector>

#include <glm/glm.hpp>

#include "core/mesh.h"
#include "geometry/tangent_convention.h"
#include "core/image.h"

namespace nm::bake {

enum class Space { Object, Tangent };

// Which hit along the normal line is used (ATI NormalMapper's c/f/d/b rules).
enum class HitRule {
    Closest,                     // c, C (default)
    Furthest,                    // f, F
    FurthestInFrontElseClosest,  // d, D
    NormalClosestToLowRes,       // b
};

struct BakeOptions {
    int width = 512;
    int height = 512;
    Space space = Space::Tangent;
    // Which decode the tangent-space map is made for (the low-poly frames should follow it).
    // Nmkit: the inverse of the interpolated (tangent, bitangent, unit normal) frame. MikkTSpace: exactly
    // what the MIKKTSPACE shader decodes: per sample the barycentric, unnormalised N and T, the sign of
    // the interpolated w, B = sign * cross(N, T), and x with [T B N] x = h (normalised for storage), so
    // normalize(x.x*T + x.y*B + x.z*N) == h.
    TangentConvention tangents = TangentConvention::Nmkit;
    // MikkTSpace only. perVertexBitangent: B = sign * cross(N, T) at each vertex, interpolated (Unity's
    // built-in shaders, Godot) instead of per pixel from the interpolated N, T. normalizedBasis: T, B, N
    // each normalised per pixel before the decode (Godot). Flags, not conventions: the mesh's frames
    // are the same MikkTSpace ones, only the shader assembles them differently (bake/engine_preset.h).
    bool perVertexBitangent = false;
    bool normalizedBasis = false;
    HitRule rule = HitRule::Closest;
    // On equidistant hits: true prefers the hit whose normal is closer to the low-poly normal (ATI's
    // upper-case rules), false the one in front (lower case).
    bool tieByNormal = true;
    bool frontOnly = false;  // ATI X: ignore hits behind the low-poly surface
    float maxDistance = std::numeric_limits<float>::infinity();
    // > 0: rays start this far out along the low-poly normal and go inwards (a uniform cage).
    float extrusion = 0.0f;
    // A cage: triangle t of the cage corresponds to triangle t of the low-poly mesh; rays start on the
    // cage and go through the low-poly surface point. Overrides `extrusion`.
    const Mesh* cage = nullptr;
    int samples = 1;          // per texel (ATI sizes 5, 10, ..., 122 give a stratified grid + centre)
    // Explicit sub-texel sample offsets in texel units (centre = (0,0)); when set, `samples` is ignored.
    std::vector<glm::vec2> sampleOffsets;
    // Hits whose high-poly normal has a cosine to the low-poly normal at or below this are skipped: the
    // next hit along the same ray is taken, and a sample without any falls back to the low-poly normal
    // (a miss). The default 0 never stores a normal facing away from the surface (ATI's cutoff is 0.1);
    // below -1 every hit is accepted and those facing away are only counted (Stats::facingAwayHits).
    float minNormalCosine = 0.0f;
    // Conservative coverage: texels a triangle touches but whose centre lies outside it are baked at the
    // nearest point of the triangle (ATI's edge copy). false: only texels whose centre is inside.
    bool conservative = true;
    int occlusionRays = 0;    // 0: no occlusion map
    int bentRays = 0;         // 0: no bent-normal map
    bool displacement = false;
    // Extra maps (docs/bake.md, "Maps"); each Maps image stays empty unless asked for.
    bool curvature = false;          // signed mean curvature of the high-poly at the hit (1/length, convex > 0)
    float curvatureScale = 0.0f;     // r of encodeCurvature (a length); 0: 1/20 of the high-poly bounds diagonal
    int thicknessRays = 0;           // cosine-weighted rays into the surface per texel; 0: no thickness map
    float thicknessDistance = 0.0f;  // a thickness ray's cap; 0: 1/10 of the high-poly bounds diagonal
    bool position = false;           // the hit point normalised to positionBounds
    Bounds positionBounds;           // empty (min == max, the default): the high-poly bounds
    bool heightMap = false;          // displacement normalised over its own min..max (bakes displacement too)
    int dilate = 10;          // texels of gutter filled past chart borders
    int threads = 0;          // 0: all cores
    // Optional change of the high-poly normal at a hit (e.g. a height map through the high-poly uvs).
    // Called concurrently; must be a pure function of its arguments.
    std::function<glm::vec3(std::uint32_t triangle, const glm::vec3& barycentrics, const glm::vec3& normal)>
        perturbHighNormal;
    // Called now and then with the finished fraction (from worker threads, one call at a time).
    std::function<void(double)> progress;
};

struct Stats {
    std::uint64_t texels = 0;             // width * height
    std::uint64_t coveredTexels = 0;      // texels the uv layout touches
    std::uint64_t dilatedTexels = 0;      // gutter texels filled by dilation
    std::uint64_t samples = 0;            // surface samples (covered texels * samples per texel)
    std::uint64_t rays = 0;               // rays cast to find hits
    std::uint64_t hits = 0;               // samples that found a high-poly surface
    std::uint64_t misses = 0;             // samples that fell back to the low-poly normal
    std::uint64_t occlusionRays = 0;      // hemisphere rays (occlusion and bent normals)
    std::uint64_t escapedRays = 0;        // hemisphere rays that reached the sky
    std::uint64_t degenerateUvTriangles = 0;
    std::uint64_t degenerateTexels = 0;   // covered texels without any usable normal (left to dilation)
    // Samples whose tangent basis is singular (tangent parallel to the normal, or zero): the vector is
    // expressed in an orthonormal frame around the normal instead.
    std::uint64_t degenerateFrames = 0;
    // Chosen hits whose high-poly normal faces away from the low-poly normal (cosine <= 0): kept, since the
    // cutoff (minNormalCosine) allows them, and counted so that a report can say where.
    std::uint64_t facingAwayHits = 0;
    std::uint64_t thicknessRays = 0;      // rays cast into the surface for the thickness map
    // Samples whose rays, cast into the whole scene (BakeGroups::everything), meet another group's surface
    // nearer than their own group's hit: the texels a bake without groups would have bled into.
    std::uint64_t crossGroupSamples = 0;
    double seconds = 0.0;
    // Where the seconds went: the uv raster, the BVH build when bake() builds it (beside the raster, on
    // another thread), the rays and shading of every tile, and dilation.
    double rasterSeconds = 0.0, bvhSeconds = 0.0, traceSeconds = 0.0, dilateSeconds = 0.0;

    Stats& operator+=(const Stats& other);  // every count and the seconds summed
};

enum TexelQuality : std::uint8_t { kHit = 0, kFacingAway = 1, kMissed = 2 };

struct Maps {
    int width = 0, height = 0;
    Image normals;       // 3 channels, unit vectors in the chosen space (not encoded)
    Image occlusion;     // 1 channel in [0,1], 1 = unoccluded (empty unless asked for)
    Image bentNormals;   // 3 channels, unit vectors in the chosen space (empty unless asked for)
    Image displacement;  // 1 channel, signed distance from the low-poly surface along its normal
    // Per texel: 0 background, 1 baked, 2 filled by dilation.
    std::vector<std::uint8_t> coverage;
    // Per baked texel, its worst sample: kHit, kFacingAway (a hit facing away from the low-poly surface) or
    // kMissed (no hit: the low-poly normal was used). kHit elsewhere.
    std::vector<std::uint8_t> quality;
    Image curvature;     // 1 channel, signed mean curvature in 1/length (0 where no high-poly was hit)
    Image thickness;     // 1 channel in [0,1]: mean inward distance / thicknessDistance (1 = thick or open)
    Image position;      // 3 channels in [0,1]: the hit (or surface) point normalised to positionBounds
    Image heightMap;     // 1 channel in [0,1]: (displacement - heightMin) / (heightMax - heightMin), dilated
    // The values the extra maps were made with (defaults resolved).
    float curvatureScale = 0.0f;
    float thicknessDistance = 0.0f;
    Bounds positionBounds;
    float heightMin = 0.0f, heightMax = 0.0f;
};

// Throws nm::Error when the low-poly mesh has no uvs, when tangent space is asked for and the low-poly
// mesh has no tangent frames, or when a setting is out of range. Meshes without normals get smooth
// area-weighted vertex normals (nm::computeSmoothNormals).
Maps bake(const Mesh& low, const Mesh& high, const BakeOptions& settings, Stats* stats = nullptr);

struct UvRaster;

// The high-poly side of a bake (its BVH and per-triangle table), built once for many bakes of the same
// high-poly mesh (the --target-error calibration). Meshes without normals get smooth ones on a copy.
class PreparedHigh {
public:
    // Keeps a reference to `high` (when it has normals): the mesh must outlive this object.
    // buildOnEveryThread: the BVH of a small mesh too is built on every thread of the calling arena, with
    // the tie rule (bake/ray_scene.h): for bakes that cast many more hemisphere rays than closest-hit ones.
    explicit PreparedHigh(const Mesh& high, bool buildOnEveryThread = false);
    PreparedHigh(Mesh&&) = delete;
    ~PreparedHigh();
    PreparedHigh(const PreparedHigh&) = delete;
    PreparedHigh& operator=(const PreparedHigh&) = delete;
    const Mesh& mesh() const;  // with normals
    struct Impl;
    const Impl& impl() const { return *impl_; }
    // Per-vertex mean curvature for curvature bakes (bake/curvature.h): computed on the first call, once
    // (thread-safe); bake() calls it when BakeOptions::curvature is set.
    void prepareCurvature() const;

private:
    std::unique_ptr<Impl> impl_;
};

// bake() with a high-poly side prepared before (no BVH build).
Maps bake(const Mesh& low, const PreparedHigh& high, const BakeOptions& settings, Stats* stats = nullptr);

// Several objects baked into one uv layout: low-poly triangle t is traced only against the high-poly of
// group triangleGroup[t], so parts that touch or interpenetrate do not bleed into each other.
struct BakeGroups {
    std::vector<const PreparedHigh*> high;     // one per group; each must outlive the bake
    std::vector<std::uint32_t> triangleGroup;  // one per low-poly triangle (may be empty with one group)
    // Occlusion and bent-normal rays against this (e.g. the whole scene: a part shadowed by its neighbour);
    // nullptr: against the texel's own group.
    const PreparedHigh* occluders = nullptr;
    // The whole scene and the group of each of its triangles: each sample's rays are also cast into it, to
    // count the samples whose closest hit there is another group's (what a bake without groups would take:
    // Stats::crossGroupSamples). nullptr: not counted. A triangle of no group has the group high.size().
    const PreparedHigh* everything = nullptr;
    std::vector<std::uint32_t> everythingGroup;
};

// bake() of groups; `groupStats`, when given, receives each group's statistics (texels, hits, misses...).
// The texels of each group are the same bytes as a bake of that group alone, up to dilation.
Maps bake(const Mesh& low, const BakeGroups& groups, const BakeOptions& settings, Stats* stats = nullptr,
          std::vector<Stats>* groupStats = nullptr);

// Bakes only `texels` of the map `settings` describes (its width x height), with the values a full
// bake() writes there before dilation (every texel is a pure function of its coordinates). The result
// is one row: texel k of the list is pixel (k, 0); coverage 0 where the raster has no owner or no
// sample was usable. `raster` must be rasterizeUvs(low, settings.width, settings.height, settings.conservative).
Maps bakeTexels(const Mesh& low, const PreparedHigh& high, const BakeOptions& settings, const UvRaster& raster,
                const std::vector<glm::ivec2>& texels, Stats* stats = nullptr);

// n -> n * 0.5 + 0.5, with `background` where coverage is 0. Alpha (when `alpha` is not empty) is
// appended as a fourth channel.
Image encodeVectors(const Image& vectors, const std::vector<std::uint8_t>& coverage, glm::vec3 background,
                    const Image& alpha = {});
// The same with Y negated first where greenDown (-Y, DirectX-style tangent-space maps; the background
// is unchanged: its Y is 0).
Image encodeVectors(const Image& vectors, const std::vector<std::uint8_t>& coverage, glm::vec3 background,
                    bool greenDown, const Image& alpha = {});

// A signed displacement map to [0,1]: 0.5 + d / (2 * range); range = the largest |d| (returned).
Image encodeDisplacement(const Image& displacement, float* range);
// The same with a range given (one for several UDIM tiles), and the range a map would choose.
Image encodeDisplacement(const Image& displacement, float range);
float displacementRange(const Image& displacement);

// A curvature map (1/length) to [0,1]: 0.5 + H * scale / 2, clamped (0.5 = flat, > 0.5 convex).
Image encodeCurvature(const Image& curvature, float scale);

// Displacement to [0,1] over its own range on texels with coverage: (d - min) / (max - min); 0.5 everywhere
// when flat, 0 on background texels. min and max are returned.
Image encodeHeight(const Image& displacement, const std::vector<std::uint8_t>& coverage, float* min, float* max);

}  // namespace nm::bake
