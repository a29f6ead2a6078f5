#pragma once
// What the viewer draws on top of a rendered frame: text in the project's bitmap font, panels,
// a 2D image (the map view), and 3D line sets (wireframe, normals, tangent frames) depth-tested
// against the frame. Uses the context's GL table; no GL types leak into this header.
#include <memory>
#include <string_view>
#include <vector>

#include <glm/glm.hpp>

#include "core/mesh.h"
#include "gl/context.h"
#include "io/image.h"

namespace nm::app {

class Overlay {
public:
    explicit Overlay(gl::Context& context);
    ~Overlay();
    Overlay(const Overlay&) = delete;
    Overlay& operator=(const Overlay&) = delete;

    // 2D drawing in framebuffer pixels, (0, 0) = top left; batched until flush().
    void rect(float x, float y, float width, float height, const glm::vec4& color);
    // Each font pixel becomes scale x scale framebuffer pixels; '\n' starts a new line.
    void text(float x, float y, std::string_view text, const glm::vec4& color, int scale = 2);
    // The image set by setImage(), stretched over the rectangle.
    void image(float x, float y, float width, float height);
    // Draws what was batched (blended, no depth test).
    void flush();

    void setImage(const Image& image);
    bool hasImage() const;

    // A set of 3D line segments (point pairs in object space) kept on the GPU.
    int addLineSet(const std::vector<glm::vec3>& points);
    void clearLineSets();
    // Draws set `id` with depth test against the current frame, nudged towards the viewer so lines
    // lying on the surface win.
    void drawLines(int id, const glm::mat4& modelViewProjection, const glm::vec4& color);

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// Line sets for a mesh: every triangle edge once; a segment per vertex along the normal, tangent
// or bitangent, `length` long (empty when the mesh lacks that attribute).
std::vector<glm::vec3> wireframeLines(const Mesh& mesh);
enum class VertexVector { Normal, Tangent, Bitangent };
std::vector<glm::vec3> vertexVectorLines(const Mesh& mesh, VertexVector which, float length);

}  // namespace nm::app
