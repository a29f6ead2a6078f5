#include "render/prepass.h"

#include <fmt/format.h>

#include "core/error.h"
#include "render/renderer.h"
#include "render/subsurface.h"

namespace nm::render {
namespace {

// Texture-space subsurface scattering: the light entering each texel, gathered per vertex.
class SubsurfacePrepass : public Prepass {
public:
    // Building the transfer table draws a position pass: the declaring effect and variant come back after it.
    SubsurfacePrepass(std::string effect, Renderer& renderer, const Mesh& mesh)
        : effect_(std::move(effect)), renderer_(renderer), variant_(renderer.features()), transfer_(renderer, mesh) {
        renderer_.setEffect(effect_, &variant_);
    }
    void run(const Camera& camera, const Lighting& lighting) override {
        const std::set<std::string> variant = renderer_.features();
        prepareSubsurface(renderer_, transfer_, camera, lighting);
        renderer_.setEffect(effect_, &variant);
    }

private:
    std::string effect_;
    Renderer& renderer_;
    std::set<std::string> variant_;  // declared before transfer_: read before its position pass
    SubsurfaceTransfer transfer_;
};

}  // namespace

bool isKnownPrepass(const std::string& name) { return name == "subsurface"; }

std::unique_ptr<Prepass> makePrepass(const EffectDescription& effect, Renderer& renderer, const Mesh& mesh,
                                     const std::string& meshName) {
    if (!effect.prepass) throw Error(fmt::format("effect '{}' declares no prepass", effect.name));
    if (!mesh.hasUvs())
        throw Error(
            fmt::format("{}: effect '{}' draws the mesh into its uv layout, and the mesh has no uvs", meshName, effect.name));
    if (effect.prepass->name == "subsurface") return std::make_unique<SubsurfacePrepass>(effect.name, renderer, mesh);
    fail(effect.file, fmt::format("unknown prepass '{}' (expected subsurface)", effect.prepass->name));
}

}  // namespace nm::render
