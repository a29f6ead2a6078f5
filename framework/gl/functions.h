#pragma once
// The one GL function table. Internal to framework/gl and framework/render: it includes
// <GL/glcorearb.h>, so public headers only forward-declare nm::gl::Functions.
// Entries are filled from a getProcAddress callback (GLFW or OSMesa), never from linking libGL
// (STACK.md pitfall 3). Only the entry points the framework uses are listed.
#include <string>

#include <GL/glcorearb.h>

// X(function pointer type, member name, GL symbol)
#define NMKIT_GL_FUNCTIONS(X)                                                        \
    X(PFNGLGETSTRINGPROC, GetString, glGetString)                                    \
    X(PFNGLGETINTEGERVPROC, GetIntegerv, glGetIntegerv)                              \
    X(PFNGLGETERRORPROC, GetError, glGetError)                                       \
    X(PFNGLENABLEPROC, Enable, glEnable)                                             \
    X(PFNGLDISABLEPROC, Disable, glDisable)                                          \
    X(PFNGLDEPTHFUNCPROC, DepthFunc, glDepthFunc)                                    \
    X(PFNGLDEPTHMASKPROC, DepthMask, glDepthMask)                                    \
    X(PFNGLBLENDFUNCPROC, BlendFunc, glBlendFunc)                                    \
    X(PFNGLSCISSORPROC, Scissor, glScissor)                                          \
    X(PFNGLBUFFERSUBDATAPROC, BufferSubData, glBufferSubData)                        \
    X(PFNGLVIEWPORTPROC, Viewport, glViewport)                                       \
    X(PFNGLCLEARCOLORPROC, ClearColor, glClearColor)                                 \
    X(PFNGLCLEARDEPTHPROC, ClearDepth, glClearDepth)                                 \
    X(PFNGLCLEARPROC, Clear, glClear)                                                \
    X(PFNGLFINISHPROC, Finish, glFinish)                                             \
    X(PFNGLPIXELSTOREIPROC, PixelStorei, glPixelStorei)                              \
    X(PFNGLREADBUFFERPROC, ReadBuffer, glReadBuffer)                                 \
    X(PFNGLREADPIXELSPROC, ReadPixels, glReadPixels)                                 \
    X(PFNGLCREATESHADERPROC, CreateShader, glCreateShader)                           \
    X(PFNGLSHADERSOURCEPROC, ShaderSource, glShaderSource)                           \
    X(PFNGLCOMPILESHADERPROC, CompileShader, glCompileShader)                        \
    X(PFNGLGETSHADERIVPROC, GetShaderiv, glGetShaderiv)                              \
    X(PFNGLGETSHADERINFOLOGPROC, GetShaderInfoLog, glGetShaderInfoLog)               \
    X(PFNGLDELETESHADERPROC, DeleteShader, glDeleteShader)                           \
    X(PFNGLCREATEPROGRAMPROC, CreateProgram, glCreateProgram)                        \
    X(PFNGLATTACHSHADERPROC, AttachShader, glAttachShader)                           \
    X(PFNGLBINDATTRIBLOCATIONPROC, BindAttribLocation, glBindAttribLocation)         \
    X(PFNGLLINKPROGRAMPROC, LinkProgram, glLinkProgram)                              \
    X(PFNGLGETPROGRAMIVPROC, GetProgramiv, glGetProgramiv)                           \
    X(PFNGLGETPROGRAMINFOLOGPROC, GetProgramInfoLog, glGetProgramInfoLog)            \
    X(PFNGLDELETEPROGRAMPROC, DeleteProgram, glDeleteProgram)                        \
    X(PFNGLUSEPROGRAMPROC, UseProgram, glUseProgram)                                 \
    X(PFNGLGETUNIFORMLOCATIONPROC, GetUniformLocation, glGetUniformLocation)         \
    X(PFNGLGETACTIVEATTRIBPROC, GetActiveAttrib, glGetActiveAttrib)                  \
    X(PFNGLGETACTIVEUNIFORMPROC, GetActiveUniform, glGetActiveUniform)               \
    X(PFNGLUNIFORM1IPROC, Uniform1i, glUniform1i)                                    \
    X(PFNGLUNIFORM1FVPROC, Uniform1fv, glUniform1fv)                                 \
    X(PFNGLUNIFORM2FVPROC, Uniform2fv, glUniform2fv)                                 \
    X(PFNGLUNIFORM3FVPROC, Uniform3fv, glUniform3fv)                                 \
    X(PFNGLUNIFORM4FVPROC, Uniform4fv, glUniform4fv)                                 \
    X(PFNGLUNIFORMMATRIX3FVPROC, UniformMatrix3fv, glUniformMatrix3fv)               \
    X(PFNGLUNIFORMMATRIX4FVPROC, UniformMatrix4fv, glUniformMatrix4fv)               \
    X(PFNGLGENBUFFERSPROC, GenBuffers, glGenBuffers)                                 \
    X(PFNGLBINDBUFFERPROC, BindBuffer, glBindBuffer)                                 \
    X(PFNGLBUFFERDATAPROC, BufferData, glBufferData)                                 \
    X(PFNGLDELETEBUFFERSPROC, DeleteBuffers, glDeleteBuffers)                        \
    X(PFNGLGENVERTEXARRAYSPROC, GenVertexArrays, glGenVertexArrays)                  \
    X(PFNGLBINDVERTEXARRAYPROC, BindVertexArray, glBindVertexArray)                  \
    X(PFNGLDELETEVERTEXARRAYSPROC, DeleteVertexArrays, glDeleteVertexArrays)         \
    X(PFNGLENABLEVERTEXATTRIBARRAYPROC, EnableVertexAttribArray, glEnableVertexAttribArray) \
    X(PFNGLVERTEXATTRIBPOINTERPROC, VertexAttribPointer, glVertexAttribPointer)      \
    X(PFNGLDRAWELEMENTSPROC, DrawElements, glDrawElements)                           \
    X(PFNGLDRAWARRAYSPROC, DrawArrays, glDrawArrays)                                 \
    X(PFNGLGENTEXTURESPROC, GenTextures, glGenTextures)                              \
    X(PFNGLDELETETEXTURESPROC, DeleteTextures, glDeleteTextures)                     \
    X(PFNGLBINDTEXTUREPROC, BindTexture, glBindTexture)                              \
    X(PFNGLACTIVETEXTUREPROC, ActiveTexture, glActiveTexture)                        \
    X(PFNGLTEXIMAGE2DPROC, TexImage2D, glTexImage2D)                                 \
    X(PFNGLTEXPARAMETERIPROC, TexParameteri, glTexParameteri)                        \
    X(PFNGLGENERATEMIPMAPPROC, GenerateMipmap, glGenerateMipmap)                     \
    X(PFNGLGENFRAMEBUFFERSPROC, GenFramebuffers, glGenFramebuffers)                  \
    X(PFNGLDELETEFRAMEBUFFERSPROC, DeleteFramebuffers, glDeleteFramebuffers)         \
    X(PFNGLBINDFRAMEBUFFERPROC, BindFramebuffer, glBindFramebuffer)                  \
    X(PFNGLCHECKFRAMEBUFFERSTATUSPROC, CheckFramebufferStatus, glCheckFramebufferStatus) \
    X(PFNGLFRAMEBUFFERRENDERBUFFERPROC, FramebufferRenderbuffer, glFramebufferRenderbuffer) \
    X(PFNGLGENRENDERBUFFERSPROC, GenRenderbuffers, glGenRenderbuffers)               \
    X(PFNGLDELETERENDERBUFFERSPROC, DeleteRenderbuffers, glDeleteRenderbuffers)      \
    X(PFNGLBINDRENDERBUFFERPROC, BindRenderbuffer, glBindRenderbuffer)               \
    X(PFNGLRENDERBUFFERSTORAGEMULTISAMPLEPROC, RenderbufferStorageMultisample, glRenderbufferStorageMultisample) \
    X(PFNGLBLITFRAMEBUFFERPROC, BlitFramebuffer, glBlitFramebuffer)

namespace nm::gl {

using ProcAddressFn = void* (*)(const char* name);

struct Functions {
#define NMKIT_GL_MEMBER(type, member, symbol) type member = nullptr;
    NMKIT_GL_FUNCTIONS(NMKIT_GL_MEMBER)
#undef NMKIT_GL_MEMBER
};

// Fills every entry through getProcAddress (with a context current). Throws nm::Error naming the
// first entry point the driver does not provide.
void loadFunctions(Functions& gl, ProcAddressFn getProcAddress, const std::string& contextName);

// "GL_INVALID_ENUM" etc.
const char* errorName(GLenum error);

}  // namespace nm::gl
