#include "ibrflow/gl/program.h"

#include <vector>

namespace ibrflow::gl {
namespace {

GLenum gl_stage(Stage s) {
  switch (s) {
    case Stage::Vertex:
      return GL_VERTEX_SHADER;
    case Stage::Geometry:
      return GL_GEOMETRY_SHADER;
    case Stage::Fragment:
      return GL_FRAGMENT_SHADER;
    case Stage::Compute:
      return GL_COMPUTE_SHADER;
  }
  return GL_VERTEX_SHADER;
}

// The info log of a shader (glGetShaderiv/InfoLog) or a program (...Program...).
template <class Iv, class Log>
std::string info_log(GLuint id, Iv get_iv, Log get_log) {
  GLint n = 0;
  get_iv(id, GL_INFO_LOG_LENGTH, &n);
  std::string log(static_cast<std::size_t>(n > 0 ? n : 0), '\0');
  if (n > 0) get_log(id, n, nullptr, log.data());
  while (!log.empty() && (log.back() == '\0' || log.back() == '\n')) log.pop_back();
  return log.empty() ? "(no log)" : log;
}
std::string shader_log(GLuint id) { return info_log(id, glGetShaderiv, glGetShaderInfoLog); }
std::string program_log(GLuint id) { return info_log(id, glGetProgramiv, glGetProgramInfoLog); }

}  // namespace

std::string_view to_string(Stage s) {
  switch (s) {
    case Stage::Vertex:
      return "vertex";
    case Stage::Geometry:
      return "geometry";
    case Stage::Fragment:
      return "fragment";
    case Stage::Compute:
      return "compute";
  }
  return "?";
}

Program::Program(std::string name, std::initializer_list<std::pair<Stage, std::string_view>> sources)
    : name_(std::move(name)) {
  const std::string where = "program '" + name_ + "'";
  std::vector<Object> shaders;
  for (const auto& [stage, src] : sources) {
    Object sh(ObjectKind::Shader, glCreateShader(gl_stage(stage)));
    if (!sh) throw GlError(where + ": glCreateShader failed (is a context current?)");
    const char* text = src.data();
    const auto len = static_cast<GLint>(src.size());
    glShaderSource(sh.id(), 1, &text, &len);
    glCompileShader(sh.id());
    GLint ok = 0;
    glGetShaderiv(sh.id(), GL_COMPILE_STATUS, &ok);
    if (!ok)
      throw GlError(where + ": " + std::string(to_string(stage)) + " shader does not compile:\n" + shader_log(sh.id()));
    shaders.push_back(std::move(sh));
  }
  program_ = Object(ObjectKind::Program, glCreateProgram());
  for (const auto& sh : shaders) glAttachShader(program_.id(), sh.id());
  glLinkProgram(program_.id());
  GLint ok = 0;
  glGetProgramiv(program_.id(), GL_LINK_STATUS, &ok);
  if (!ok) throw GlError(where + ": does not link:\n" + program_log(program_.id()));
  for (const auto& sh : shaders) glDetachShader(program_.id(), sh.id());
  check(("building " + where).c_str());
}

GLint Program::location(const std::string& u) const {
  auto it = locations_.find(u);
  if (it == locations_.end()) it = locations_.emplace(u, glGetUniformLocation(program_.id(), u.c_str())).first;
  return it->second;
}

void Program::set(const std::string& u, int v) const { glProgramUniform1i(id(), location(u), v); }
void Program::set(const std::string& u, unsigned v) const { glProgramUniform1ui(id(), location(u), v); }
void Program::set(const std::string& u, float v) const { glProgramUniform1f(id(), location(u), v); }
void Program::set_vec2(const std::string& u, const float* v) const { glProgramUniform2fv(id(), location(u), 1, v); }
void Program::set_vec3(const std::string& u, const float* v) const { glProgramUniform3fv(id(), location(u), 1, v); }
void Program::set_vec4(const std::string& u, const float* v) const { glProgramUniform4fv(id(), location(u), 1, v); }
void Program::set_mat3(const std::string& u, const float* m) const {
  glProgramUniformMatrix3fv(id(), location(u), 1, GL_FALSE, m);
}
void Program::set_mat4(const std::string& u, const float* m) const {
  glProgramUniformMatrix4fv(id(), location(u), 1, GL_FALSE, m);
}

}  // namespace ibrflow::gl
