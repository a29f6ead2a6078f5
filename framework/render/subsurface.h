#pragma once
// Texture-space subsurface scattering (the article's outlook, after Carr et al., "GPU Algorithms for
// Radiosity and Subsurface Scattering"), as three steps:
//  1. once: the mesh is drawn into its uv layout writing object-space positions (effect
//     subsurface-layout with POSITIONS); each covered texel becomes a sample with a position and an
//     area, and a transfer table holds, per vertex, the weight of every sample: a diffusion kernel
//     exp(-r / l) / (2 pi l^2) times the sample's area, normalised per vertex so uniform light
//     scatters to exactly albedo * light;
//  2. per frame: the lit mesh is drawn into its uv layout (light entering per texel), read back, and
//     gathered per vertex through the table (scattered light is low frequency: per vertex suffices);
//  3. the subsurface effect renders with those per-vertex intensities (texture role
//     "subsurface-vertex-light", one texel per vertex).
#include <cstddef>
#include <vector>

#include <glm/glm.hpp>

#include "core/mesh.h"
#include "core/image.h"

namespace nm::render {

class Renderer;
struct Camera;
struct Lighting;

struct SubsurfaceOptions {
    int layoutSize = 64;            // uv-layout passes are layoutSize^2 texels
    float meanFreePath = 0.15f;     // l, in object units: how far light travels under the surface
    glm::vec3 albedo{0.95f, 0.50f, 0.40f};  // colour the scattered light takes on (skin-like)
};

class SubsurfaceTransfer {
public:
    // Runs the position pass with `renderer` (whose mesh must be `mesh`) and builds the table.
    SubsurfaceTransfer(Renderer& renderer, const Mesh& mesh, const SubsurfaceOptions& settings = {});
    // Per-vertex scattered light from a uv-layout light image (layoutSize^2, alpha = covered), as
    // the "subsurface-vertex-light" texture: RGB, rows of up to 1024 vertices, values in [0,1].
    Image gather(const Image& lightLayout) const;
    std::size_t sampleCount() const { return samples_.size(); }
    std::size_t vertexCount() const { return vertexCount_; }
    const SubsurfaceOptions& settings() const { return settings_; }

private:
    SubsurfaceOptions settings_;
    std::size_t vertexCount_ = 0;
    std::vector<std::size_t> samples_;  // texel index (y * size + x) of each sample
    std::vector<float> weights_;        // vertexCount x samples, row-major
};

// Steps 2 and 3: the light pass, the gather, the texture upload, then setEffect("subsurface").
void prepareSubsurface(Renderer& renderer, const SubsurfaceTransfer& transfer, const Camera& camera,
                       const Lighting& lighting);

}  // namespace nm::render
