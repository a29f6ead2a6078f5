#pragma once
// Effects are data: effects/NAME.effect names the GLSL stage files, the vertex attributes and
// textures the shaders read, optional features (#defines) and parameters with defaults.
// A variant = an effect + the set of features switched on; only that variant's inputs exist.
//
// File format, one declaration per line ('#' starts a comment):
//   effect NAME
//   summary TEXT...
//   glsl 330                                  GLSL version of the prelude (default 330)
//   stage vertex|fragment FILE [FILE...]      sources concatenated in order (shared code first)
//   feature NAME on|off [when ROLE...]        a #define the variant may switch (default given); with
//                                             'when', a material turns it on exactly when it has every
//                                             listed map role (featuresForMaterial); besides map roles a
//                                             material has the fact "mikktspace-tangents" when the mesh's
//                                             frames are MikkTSpace (Renderer::setTangentConvention)
//   attribute position|normal|uv|tangent|bitangent [if FEATURE]
//   texture UNIFORM ROLE [if FEATURE]         ROLE: which material image feeds the sampler, e.g. normal-map
//   parameter UNIFORM float|vec2|vec3|vec4 DEFAULT... [if FEATURE]
//   bind UNIFORM SEMANTIC [if FEATURE]        the renderer supplies UNIFORM from SEMANTIC (see Semantic)
//   needs ROLE [ROLE...]                      the material must have at least one of these roles
//   prepass NAME ROLE                         before each frame the renderer's prepass NAME runs
//                                             (render/prepass.h) and makes the map ROLE, which no
//                                             material then supplies; prepasses draw the uv layout,
//                                             so the mesh needs uvs
//   extends EFFECT                            first line only: start from EFFECT.effect's declarations;
//                                             a later feature, stage, texture, parameter or bind line
//                                             naming what it declares replaces that declaration in place
//   include FILE                              FILE's declarations here, as if written here (FILE beside
//                                             this one; shared blocks are NAME.effect-part files)
// 'if FEATURE' may be 'if !FEATURE' (only while FEATURE is off).
// Without bind lines the renderer still binds the historical names uModelViewProjection,
// uLightDirObject and uEyePosObject to their semantics. Unknown keywords are errors.
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

namespace nm::render {

enum class Attribute { Position, Normal, Uv, Tangent, Bitangent };
inline constexpr int kAttributeCount = 5;
// The fixed location and GLSL name ("aPosition", ...) of each attribute.
int attributeLocation(Attribute a);
const char* attributeGlslName(Attribute a);
const char* attributeName(Attribute a);  // as written in .effect files

enum class Stage { Vertex, Fragment };

// Values the renderer computes per frame; the name is what a 'bind' line writes.
enum class Semantic {
    WorldViewProjection,  // world-view-projection     mat4  object -> clip
    LightDirection,       // light-direction           vec3  unit, towards the light, object space
    EyePosition,          // eye-position              vec3  camera position, object space
    NormalToWorld,        // normal-to-world           mat3  object-space normals -> world (inverse transpose of the model)
    ShIrradiance,         // sh-irradiance             vec3[9]  environment irradiance SH (render/sh_irradiance.h)
};
inline constexpr int kSemanticCount = 5;
const char* semanticName(Semantic s);

struct EffectDescription {
    struct Source {
        Stage stage;
        std::vector<std::filesystem::path> files;
        std::filesystem::path declaredIn;  // the .effect file with the stage line (a parent's, with extends)
        std::size_t line;                  // in that file
    };
    struct Feature {
        std::string name;
        bool enabledByDefault;
        std::vector<std::string> whenRoles;  // empty: not driven by the material
    };
    struct Binding {
        std::string uniform;
        Semantic semantic;
        std::string condition;
    };
    struct AttributeUse {
        Attribute attribute;
        std::string condition;  // feature name or empty
    };
    struct TextureUse {
        std::string uniform, role, condition;
    };
    struct Parameter {
        std::string uniform;
        int components;  // 1..4
        std::vector<float> defaults;
        std::string condition;
    };

    std::string name;
    std::string summary;
    std::filesystem::path file;  // the .effect file
    int glslVersion = 330;
    std::vector<Source> stages;
    std::vector<Feature> features;
    std::vector<AttributeUse> attributes;
    std::vector<TextureUse> textures;
    std::vector<Parameter> parameters;
    std::vector<Binding> bindings;
    std::vector<std::vector<std::string>> needs;  // each: one of these roles
    struct Prepass {
        std::string name, makesRole;
    };
    std::optional<Prepass> prepass;

    // Whether the material must supply the map `role` (a prepass's own map it need not).
    bool suppliedByMaterial(const std::string& role) const { return !prepass || prepass->makesRole != role; }

    // The features on by default, or those in `requested` (throws naming unknown features).
    std::set<std::string> resolveFeatures(const std::set<std::string>* requested = nullptr) const;
    // What a variant reads.
    std::vector<Attribute> attributesFor(const std::set<std::string>& features) const;
    std::vector<TextureUse> texturesFor(const std::set<std::string>& features) const;
    std::vector<Parameter> parametersFor(const std::set<std::string>& features) const;
    // Declared bindings, plus the historical uniform names for semantics no active bind line names.
    std::vector<Binding> bindingsFor(const std::set<std::string>& features) const;
    // The variant a material needs: features with 'when' are on exactly when the material has all
    // their roles; the others keep their defaults.
    std::set<std::string> featuresForMaterial(const std::set<std::string>& materialRoles) const;
};

// Parses an .effect file; errors name file and line.
EffectDescription parseEffect(const std::filesystem::path& file);

// Where effects live: $NMKIT_EFFECTS_DIR if set, else the source tree's effects/.
std::filesystem::path defaultEffectsDir();
// Names of the NAME.effect files in dir, sorted.
std::vector<std::string> availableEffects(const std::filesystem::path& dir);
// dir/NAME.effect parsed; an unknown name is an error listing the available effects.
EffectDescription loadEffect(const std::filesystem::path& dir, const std::string& name);

// One stage's source as compiled: prelude + files, with a map from compiled line numbers back
// to (file, line). Built without GL so it can be tested.
struct StageSource {
    struct Segment {
        std::size_t firstLine;  // first compiled line (1-based) of this file
        std::size_t lineCount;
        std::filesystem::path file;
    };
    Stage stage;
    std::string text;
    std::size_t preludeLines = 0;
    std::vector<Segment> segments;

    // "file:line" for a compiled line number (or "prelude line N").
    std::string locate(std::size_t compiledLine) const;
    // Rewrites a driver info log (Mesa "0:12(5): error: ...", NVIDIA "0(12) : error ...") so each
    // message starts with the source file and line.
    std::string mapLog(const std::string& log) const;
};

StageSource assembleStage(const EffectDescription& effect, const EffectDescription::Source& source,
                          const std::set<std::string>& features);

}  // namespace nm::render
