// OSMesa offscreen context. gl.h is suppressed so only <GL/glcorearb.h> declares GL (STACK.md pitfall 3).
#include "gl/functions.h"

#define __gl_h_
#define GLAPIENTRY APIENTRY
#ifndef GLAPI
#define GLAPI extern
#endif
#include <GL/osmesa.h>

#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "gl/context.h"

namespace nm::gl {
namespace {

void* osmesaProcAddress(const char* name) { return reinterpret_cast<void*>(OSMesaGetProcAddress(name)); }

class OffscreenContext final : public Context {
public:
    OffscreenContext(int width, int height) : width_(width), height_(height) {
        if (width <= 0 || height <= 0) throw Error(fmt::format("offscreen context: bad size {}x{}", width, height));
        // Newest first: 4.5 core is what Mesa 22 gives; anything from 3.3 up is enough.
        for (auto [major, minor] : {std::pair{4, 5}, {4, 1}, {3, 3}}) {
            const int attribs[] = {OSMESA_FORMAT, OSMESA_RGBA, OSMESA_DEPTH_BITS, 24, OSMESA_STENCIL_BITS, 0,
                                   OSMESA_PROFILE, OSMESA_CORE_PROFILE, OSMESA_CONTEXT_MAJOR_VERSION, major,
                                   OSMESA_CONTEXT_MINOR_VERSION, minor, 0};
            context_ = OSMesaCreateContextAttribs(attribs, nullptr);
            if (context_) break;
        }
        if (!context_) throw Error("offscreen context: OSMesa could not create a core profile context >= 3.3");
        buffer_.resize(static_cast<std::size_t>(width_) * height_ * 4);
        makeCurrent();
        initFunctions(osmesaProcAddress, "offscreen context (OSMesa)");
    }
    ~OffscreenContext() override { OSMesaDestroyContext(context_); }

    void makeCurrent() override {
        if (!OSMesaMakeCurrent(context_, buffer_.data(), GL_UNSIGNED_BYTE, width_, height_))
            throw Error(fmt::format("offscreen context: OSMesaMakeCurrent failed for {}x{}", width_, height_));
    }
    int width() const override { return width_; }
    int height() const override { return height_; }
    void present() override { gl().Finish(); }

private:
    int width_, height_;
    OSMesaContext context_ = nullptr;
    std::vector<unsigned char> buffer_;
};

}  // namespace

std::unique_ptr<Context> createOffscreenContext(int width, int height) {
    return std::make_unique<OffscreenContext>(width, height);
}

}  // namespace nm::gl
