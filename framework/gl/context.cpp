#include "gl/context.h"

#include <cstring>

#include <fmt/format.h>

#include "core/error.h"
#include "gl/functions.h"

namespace nm::gl {

Context::Context() : functions_(std::make_unique<Functions>()) {}
Context::~Context() = default;

void Context::initFunctions(void* (*getProcAddress)(const char*), const std::string& contextName) {
    loadFunctions(*functions_, getProcAddress, contextName);
    GLint major = 0, minor = 0;
    functions_->GetIntegerv(GL_MAJOR_VERSION, &major);
    functions_->GetIntegerv(GL_MINOR_VERSION, &minor);
    if (major * 10 + minor < 33)
        throw Error(fmt::format("{}: OpenGL {}.{} is too old (need 3.3 core or newer)", contextName, major, minor));
}

std::string Context::description() const {
    auto str = [&](GLenum name) {
        const GLubyte* s = functions_->GetString(name);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string("(null)");
    };
    return str(GL_VERSION) + ", " + str(GL_RENDERER);
}

Image Context::readback() const {
    const Functions& gl = *functions_;
    const int w = width(), h = height();
    std::vector<unsigned char> rgba(static_cast<std::size_t>(w) * h * 4);
    gl.BindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    gl.PixelStorei(GL_PACK_ALIGNMENT, 1);
    gl.ReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    if (GLenum e = gl.GetError(); e != GL_NO_ERROR)
        throw Error(fmt::format("readback: glReadPixels failed with {}", errorName(e)));
    Image image(w, h, 4);
    // glReadPixels rows run bottom-up; nm::Image row 0 is the top.
    for (int y = 0; y < h; ++y) {
        const unsigned char* src = rgba.data() + static_cast<std::size_t>(h - 1 - y) * w * 4;
        float* dst = image.at(0, y);
        for (int i = 0; i < w * 4; ++i) dst[i] = src[i] / 255.0f;
    }
    return image;
}

}  // namespace nm::gl
