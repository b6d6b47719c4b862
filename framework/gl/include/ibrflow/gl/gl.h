// The one place that includes OpenGL: core 4.5 prototypes straight from
// GLVND's libOpenGL (no loader needed), and the error type of ibrflow::gl.
#pragma once

#ifndef GL_GLEXT_PROTOTYPES
#define GL_GLEXT_PROTOTYPES 1
#endif
#include <GL/glcorearb.h>

#include <stdexcept>
#include <string>

namespace ibrflow::gl {

// Anything that went wrong with the context, a shader or a GL call; the
// message says which step and why (EGL/GL error names, compiler logs).
struct GlError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "GL_INVALID_OPERATION", or the number for an unknown code.
std::string error_name(GLenum e);

// Throws GlError("<what>: GL_INVALID_ENUM, ...") when glGetError reports
// anything. Cheap enough per draw call; not per vertex.
void check(const char* what);

// Whether the current context offers an extension ("GL_ARB_...").
bool has_extension(const char* name);

}  // namespace ibrflow::gl
