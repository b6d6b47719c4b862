// Shader programs built from GLSL sources, with the compiler's and linker's
// logs in the error, and uniform setters that do not need the program bound.
#pragma once

#include "ibrflow/gl/objects.h"

#include <initializer_list>
#include <map>
#include <string>
#include <string_view>
#include <utility>

namespace ibrflow::gl {

enum class Stage { Vertex, Geometry, Fragment, Compute };
std::string_view to_string(Stage s);

class Program {
 public:
  Program() = default;
  // Compiles and links; throws GlError "program '<name>': fragment shader
  // does not compile:\n<log>" (or the link log), so a typo names its line.
  Program(std::string name, std::initializer_list<std::pair<Stage, std::string_view>> sources);

  GLuint id() const { return program_.id(); }
  const std::string& name() const { return name_; }
  void use() const { glUseProgram(program_.id()); }

  // -1 when the program has no such active uniform (unused ones are
  // optimised away); setting -1 is a no-op in GL, so setters never fail.
  GLint location(const std::string& uniform) const;
  void set(const std::string& u, int v) const;
  void set(const std::string& u, unsigned v) const;
  void set(const std::string& u, float v) const;
  void set_vec2(const std::string& u, const float* v) const;
  void set_vec3(const std::string& u, const float* v) const;
  void set_vec4(const std::string& u, const float* v) const;
  void set_mat3(const std::string& u, const float* column_major) const;
  void set_mat4(const std::string& u, const float* column_major) const;

 private:
  std::string name_;
  Object program_;
  mutable std::map<std::string, GLint, std::less<>> locations_;
};

}  // namespace ibrflow::gl
