#include "gl/functions.h"

#include <fmt/format.h>

#include "core/error.h"

namespace nm::gl {

void loadFunctions(Functions& gl, ProcAddressFn getProcAddress, const std::string& contextName) {
#define NMKIT_GL_LOAD(type, member, symbol)                                                      \
    gl.member = reinterpret_cast<type>(getProcAddress(#symbol));                                 \
    if (!gl.member) throw Error(fmt::format("{}: the GL driver has no entry point {}", contextName, #symbol));
    NMKIT_GL_FUNCTIONS(NMKIT_GL_LOAD)
#undef NMKIT_GL_LOAD
}

const char* errorName(GLenum error) {
    switch (error) {
        case GL_NO_ERROR: return "GL_NO_ERROR";
        case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
        case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
        case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
        case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
        case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
        default: return "unknown GL error";
    }
}

}  // namespace nm::gl
