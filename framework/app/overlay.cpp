#include "app/overlay.h"

#include <algorithm>
#include <cstring>
#include <set>
#include <utility>

#include <fmt/format.h>
#include <glm/gtc/type_ptr.hpp>

#include "app/font.h"
#include "core/error.h"
#include "gl/functions.h"

namespace nm::app {
namespace {

// 2D: position in pixels, texel coordinates (font atlas) or uv (image), colour, mode.
constexpr const char* k2dVertex = R"(#version 330 core
layout(location = 0) in vec2 aPixel;
layout(location = 1) in vec2 aCoord;
layout(location = 2) in vec4 aColor;
layout(location = 3) in float aMode;
uniform vec2 uViewport;
out vec2 vCoord;
out vec4 vColor;
flat out int vMode;
void main() {
    vCoord = aCoord;
    vColor = aColor;
    vMode = int(aMode + 0.5);
    gl_Position = vec4(aPixel.x / uViewport.x * 2.0 - 1.0, 1.0 - aPixel.y / uViewport.y * 2.0, 0.0, 1.0);
}
)";
constexpr const char* k2dFragment = R"(#version 330 core
in vec2 vCoord;
in vec4 vColor;
flat in int vMode;
uniform sampler2D uFont;
uniform sampler2D uImage;
out vec4 fragColor;
void main() {
    if (vMode == 1) {
        float ink = texelFetch(uFont, ivec2(vCoord), 0).r;
        if (ink < 0.5) discard;
        fragColor = vColor;
    } else if (vMode == 2) {
        fragColor = vec4(texture(uImage, vCoord).rgb, 1.0);
    } else {
        fragColor = vColor;
    }
}
)";
constexpr const char* kLineVertex = R"(#version 330 core
layout(location = 0) in vec3 aPosition;
uniform mat4 uModelViewProjection;
void main() {
    gl_Position = uModelViewProjection * vec4(aPosition, 1.0);
    gl_Position.z -= 0.0005 * gl_Position.w;
}
)";
constexpr const char* kLineFragment = R"(#version 330 core
uniform vec4 uColor;
out vec4 fragColor;
void main() { fragColor = uColor; }
)";

GLuint compile(const gl::Functions& gl, GLenum type, const char* source, const char* what) {
    const GLuint shader = gl.CreateShader(type);
    gl.ShaderSource(shader, 1, &source, nullptr);
    gl.CompileShader(shader);
    GLint ok = GL_FALSE;
    gl.GetShaderiv(shader, GL_COMPILE_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        gl.GetShaderInfoLog(shader, sizeof log, nullptr, log);
        gl.DeleteShader(shader);
        throw Error(fmt::format("overlay: the {} shader does not compile: {}", what, log));
    }
    return shader;
}

GLuint link(const gl::Functions& gl, const char* vertex, const char* fragment, const char* what) {
    const GLuint vs = compile(gl, GL_VERTEX_SHADER, vertex, what);
    const GLuint fs = compile(gl, GL_FRAGMENT_SHADER, fragment, what);
    const GLuint program = gl.CreateProgram();
    gl.AttachShader(program, vs);
    gl.AttachShader(program, fs);
    gl.LinkProgram(program);
    gl.DeleteShader(vs);
    gl.DeleteShader(fs);
    GLint ok = GL_FALSE;
    gl.GetProgramiv(program, GL_LINK_STATUS, &ok);
    if (!ok) {
        char log[2048] = {};
        gl.GetProgramInfoLog(program, sizeof log, nullptr, log);
        gl.DeleteProgram(program);
        throw Error(fmt::format("overlay: the {} program does not link: {}", what, log));
    }
    return program;
}

constexpr int kFloatsPerVertex = 9;

}  // namespace

struct Overlay::Impl {
    gl::Context& context;
    const gl::Functions& gl;
    GLuint program2d = 0, programLines = 0;
    GLint uViewport = -1, uFont = -1, uImage = -1, uLineMvp = -1, uLineColor = -1;
    GLuint vertexArray2d = 0, buffer2d = 0;
    GLuint fontTexture = 0, imageTexture = 0;
    std::vector<float> batch;
    struct LineSet {
        GLuint vertexArray = 0, buffer = 0;
        GLsizei count = 0;
    };
    std::vector<LineSet> lineSets;

    Impl(gl::Context& c) : context(c), gl(c.gl()) {}

    void vertex(float x, float y, float u, float v, const glm::vec4& color, float mode) {
        batch.insert(batch.end(), {x, y, u, v, color.x, color.y, color.z, color.w, mode});
    }
    void quad(float x, float y, float w, float h, float u0, float v0, float u1, float v1, const glm::vec4& color,
              float mode) {
        vertex(x, y, u0, v0, color, mode);
        vertex(x + w, y, u1, v0, color, mode);
        vertex(x + w, y + h, u1, v1, color, mode);
        vertex(x, y, u0, v0, color, mode);
        vertex(x + w, y + h, u1, v1, color, mode);
        vertex(x, y + h, u0, v1, color, mode);
    }
};

Overlay::Overlay(gl::Context& context) : impl_(std::make_unique<Impl>(context)) {
    Impl& r = *impl_;
    const auto& gl = r.gl;
    context.makeCurrent();
    r.program2d = link(gl, k2dVertex, k2dFragment, "2D overlay");
    r.programLines = link(gl, kLineVertex, kLineFragment, "line");
    r.uViewport = gl.GetUniformLocation(r.program2d, "uViewport");
    r.uFont = gl.GetUniformLocation(r.program2d, "uFont");
    r.uImage = gl.GetUniformLocation(r.program2d, "uImage");
    r.uLineMvp = gl.GetUniformLocation(r.programLines, "uModelViewProjection");
    r.uLineColor = gl.GetUniformLocation(r.programLines, "uColor");

    gl.GenVertexArrays(1, &r.vertexArray2d);
    gl.BindVertexArray(r.vertexArray2d);
    gl.GenBuffers(1, &r.buffer2d);
    gl.BindBuffer(GL_ARRAY_BUFFER, r.buffer2d);
    const GLsizei stride = kFloatsPerVertex * sizeof(float);
    const int sizes[] = {2, 2, 4, 1};
    std::size_t offset = 0;
    for (GLuint i = 0; i < 4; ++i) {
        gl.EnableVertexAttribArray(i);
        gl.VertexAttribPointer(i, sizes[i], GL_FLOAT, GL_FALSE, stride, reinterpret_cast<const void*>(offset));
        offset += static_cast<std::size_t>(sizes[i]) * sizeof(float);
    }
    gl.BindVertexArray(0);

    const Image atlas = BitmapFont::atlas();
    std::vector<unsigned char> ink(atlas.pixels.size());
    std::transform(atlas.pixels.begin(), atlas.pixels.end(), ink.begin(),
                   [](float v) { return static_cast<unsigned char>(v > 0.5f ? 255 : 0); });
    gl.GenTextures(1, &r.fontTexture);
    gl.BindTexture(GL_TEXTURE_2D, r.fontTexture);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_R8, atlas.width, atlas.height, 0, GL_RED, GL_UNSIGNED_BYTE, ink.data());
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    if (GLenum e = gl.GetError(); e != GL_NO_ERROR)
        throw Error(fmt::format("overlay: set-up failed with {}", gl::errorName(e)));
}

Overlay::~Overlay() {
    Impl& r = *impl_;
    r.context.makeCurrent();
    clearLineSets();
    r.gl.DeleteTextures(1, &r.fontTexture);
    if (r.imageTexture) r.gl.DeleteTextures(1, &r.imageTexture);
    r.gl.DeleteBuffers(1, &r.buffer2d);
    r.gl.DeleteVertexArrays(1, &r.vertexArray2d);
    r.gl.DeleteProgram(r.program2d);
    r.gl.DeleteProgram(r.programLines);
}

void Overlay::rect(float x, float y, float width, float height, const glm::vec4& color) {
    impl_->quad(x, y, width, height, 0, 0, 0, 0, color, 0.0f);
}

void Overlay::text(float x, float y, std::string_view text, const glm::vec4& color, int scale) {
    const float s = static_cast<float>(scale);
    float penX = x, penY = y;
    for (char c : text) {
        if (c == '\n') {
            penX = x;
            penY += BitmapFont::kLineHeight * s;
            continue;
        }
        if (c != ' ') {
            const float u0 = static_cast<float>(BitmapFont::atlasIndex(c) * BitmapFont::kAdvance);
            impl_->quad(penX, penY, BitmapFont::kGlyphWidth * s, BitmapFont::kGlyphHeight * s, u0, 0,
                        u0 + BitmapFont::kGlyphWidth, BitmapFont::kGlyphHeight, color, 1.0f);
        }
        penX += BitmapFont::kAdvance * s;
    }
}

void Overlay::image(float x, float y, float width, float height) {
    // Texture row 0 holds the image's bottom row (v = 0), so the top of the rectangle gets v = 1.
    if (impl_->imageTexture) impl_->quad(x, y, width, height, 0, 1, 1, 0, glm::vec4(1.0f), 2.0f);
}

void Overlay::flush() {
    Impl& r = *impl_;
    if (r.batch.empty()) return;
    const auto& gl = r.gl;
    const int w = r.context.width(), h = r.context.height();
    gl.Viewport(0, 0, w, h);
    gl.Disable(GL_DEPTH_TEST);
    gl.Enable(GL_BLEND);
    gl.BlendFunc(GL_SRC_ALPHA, GL_ONE_MINUS_SRC_ALPHA);
    gl.UseProgram(r.program2d);
    gl.Uniform2fv(r.uViewport, 1, glm::value_ptr(glm::vec2(static_cast<float>(w), static_cast<float>(h))));
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D, r.fontTexture);
    gl.Uniform1i(r.uFont, 0);
    gl.ActiveTexture(GL_TEXTURE1);
    gl.BindTexture(GL_TEXTURE_2D, r.imageTexture ? r.imageTexture : r.fontTexture);
    gl.Uniform1i(r.uImage, 1);
    gl.BindVertexArray(r.vertexArray2d);
    gl.BindBuffer(GL_ARRAY_BUFFER, r.buffer2d);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(r.batch.size() * sizeof(float)), r.batch.data(),
                  GL_STREAM_DRAW);
    gl.DrawArrays(GL_TRIANGLES, 0, static_cast<GLsizei>(r.batch.size() / kFloatsPerVertex));
    gl.BindVertexArray(0);
    gl.Disable(GL_BLEND);
    gl.ActiveTexture(GL_TEXTURE0);
    r.batch.clear();
    if (GLenum e = gl.GetError(); e != GL_NO_ERROR)
        throw Error(fmt::format("overlay: drawing failed with {}", gl::errorName(e)));
}

void Overlay::setImage(const Image& image) {
    Impl& r = *impl_;
    const auto& gl = r.gl;
    r.context.makeCurrent();
    // 8-bit RGB is plenty for looking at a map; rows go up bottom-first like the renderer's.
    std::vector<unsigned char> rgb(static_cast<std::size_t>(image.width) * image.height * 3);
    for (int y = 0; y < image.height; ++y)
        for (int x = 0; x < image.width; ++x) {
            const float* src = image.at(x, image.height - 1 - y);
            for (int c = 0; c < 3; ++c)
                rgb[(static_cast<std::size_t>(y) * image.width + x) * 3 + c] = static_cast<unsigned char>(
                    quantize(src[std::min(c, image.channels - 1)], PixelFormat::UInt8));
        }
    if (!r.imageTexture) gl.GenTextures(1, &r.imageTexture);
    gl.ActiveTexture(GL_TEXTURE0);
    gl.BindTexture(GL_TEXTURE_2D, r.imageTexture);
    gl.PixelStorei(GL_UNPACK_ALIGNMENT, 1);
    gl.TexImage2D(GL_TEXTURE_2D, 0, GL_RGB8, image.width, image.height, 0, GL_RGB, GL_UNSIGNED_BYTE, rgb.data());
    gl.GenerateMipmap(GL_TEXTURE_2D);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    gl.TexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
}

bool Overlay::hasImage() const { return impl_->imageTexture != 0; }

int Overlay::addLineSet(const std::vector<glm::vec3>& points) {
    Impl& r = *impl_;
    const auto& gl = r.gl;
    r.context.makeCurrent();
    Impl::LineSet set;
    set.count = static_cast<GLsizei>(points.size());
    gl.GenVertexArrays(1, &set.vertexArray);
    gl.BindVertexArray(set.vertexArray);
    gl.GenBuffers(1, &set.buffer);
    gl.BindBuffer(GL_ARRAY_BUFFER, set.buffer);
    gl.BufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(points.size() * sizeof(glm::vec3)), points.data(),
                  GL_STATIC_DRAW);
    gl.EnableVertexAttribArray(0);
    gl.VertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
    gl.BindVertexArray(0);
    r.lineSets.push_back(set);
    return static_cast<int>(r.lineSets.size()) - 1;
}

void Overlay::clearLineSets() {
    Impl& r = *impl_;
    for (auto& set : r.lineSets) {
        r.gl.DeleteBuffers(1, &set.buffer);
        r.gl.DeleteVertexArrays(1, &set.vertexArray);
    }
    r.lineSets.clear();
}

void Overlay::drawLines(int id, const glm::mat4& modelViewProjection, const glm::vec4& color) {
    Impl& r = *impl_;
    const auto& set = r.lineSets.at(static_cast<std::size_t>(id));
    if (set.count == 0) return;
    const auto& gl = r.gl;
    gl.Enable(GL_DEPTH_TEST);
    gl.DepthFunc(GL_LEQUAL);
    gl.UseProgram(r.programLines);
    gl.UniformMatrix4fv(r.uLineMvp, 1, GL_FALSE, glm::value_ptr(modelViewProjection));
    gl.Uniform4fv(r.uLineColor, 1, glm::value_ptr(color));
    gl.BindVertexArray(set.vertexArray);
    gl.DrawArrays(GL_LINES, 0, set.count);
    gl.BindVertexArray(0);
    gl.DepthFunc(GL_LESS);
}

std::vector<glm::vec3> wireframeLines(const Mesh& mesh) {
    std::set<std::pair<std::uint32_t, std::uint32_t>> edges;
    for (std::size_t t = 0; t + 2 < mesh.indices.size(); t += 3)
        for (int e = 0; e < 3; ++e) {
            std::uint32_t a = mesh.indices[t + e], b = mesh.indices[t + (e + 1) % 3];
            edges.insert(std::minmax(a, b));
        }
    std::vector<glm::vec3> points;
    points.reserve(edges.size() * 2);
    for (const auto& [a, b] : edges) {
        points.push_back(mesh.positions[a]);
        points.push_back(mesh.positions[b]);
    }
    return points;
}

std::vector<glm::vec3> vertexVectorLines(const Mesh& mesh, VertexVector which, float length) {
    std::vector<glm::vec3> points;
    const std::size_t n = mesh.positions.size();
    auto vectorAt = [&](std::size_t i) -> glm::vec3 {
        switch (which) {
            case VertexVector::Normal: return mesh.normals[i];
            case VertexVector::Tangent: return glm::vec3(mesh.tangents[i]);
            case VertexVector::Bitangent: return mesh.bitangents[i];
        }
        return {};
    };
    const bool present = which == VertexVector::Normal    ? mesh.normals.size() == n
                         : which == VertexVector::Tangent ? mesh.tangents.size() == n
                                                          : mesh.bitangents.size() == n;
    if (!present || n == 0) return points;
    points.reserve(n * 2);
    for (std::size_t i = 0; i < n; ++i) {
        const glm::vec3 v = vectorAt(i);
        const float len = glm::length(v);
        if (!(len > 0.0f)) continue;
        points.push_back(mesh.positions[i]);
        points.push_back(mesh.positions[i] + v * (length / len));
    }
    return points;
}

}  // namespace nm::app
