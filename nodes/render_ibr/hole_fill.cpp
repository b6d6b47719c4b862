// Membrane hole filling on the GPU (SIBR PoissonRenderer, zero guidance):
// restrict the constrained texels down a pyramid, then from the coarsest
// level up prolong and relax the Laplace equation on the holes.
#include "internal.h"
#include "shaders.h"

#include <algorithm>
#include <string>

namespace ibrflow::render_ibr::detail {

namespace {

// Jacobi sweeps per level; the coarser level already gives the smooth part.
// The two finest levels are mostly constrained texels, so full-screen
// sweeps there cost the most and change the least: one and two.
int sweeps(std::size_t level) { return level == 0 ? 1 : level == 1 ? 2 : 4; }

std::string fs(const char* body) { return std::string(shaders::kVersion) + body; }

}  // namespace

HoleFiller::HoleFiller() {
  const std::string v = fs(shaders::kFullscreenVertex);
  restrict_ = gl::Program("hole fill restrict",
                          {{gl::Stage::Vertex, v}, {gl::Stage::Fragment, fs(shaders::kRestrictFragment)}});
  interp_ = gl::Program("hole fill interpolate",
                        {{gl::Stage::Vertex, v}, {gl::Stage::Fragment, fs(shaders::kInterpFragment)}});
  jacobi_ =
      gl::Program("hole fill jacobi", {{gl::Stage::Vertex, v}, {gl::Stage::Fragment, fs(shaders::kJacobiFragment)}});
}

void HoleFiller::resize(int width, int height) {
  if (width == width_ && height == height_) return;
  levels_.clear();
  int w = width, h = height;
  while (true) {
    Level l;
    // Level 0's constraint is the input itself; only coarser ones need one.
    if (!levels_.empty()) l.constraint = make_target(w, h, GL_RGBA16F);
    l.a = make_target(w, h, GL_RGBA16F, GL_LINEAR);
    l.b = make_target(w, h, GL_RGBA16F, GL_LINEAR);
    levels_.push_back(std::move(l));
    if (w == 1 && h == 1) break;
    w = std::max(1, (w + 1) / 2);
    h = std::max(1, (h + 1) / 2);
  }
  width_ = width;
  height_ = height;
}

void HoleFiller::run(GLuint input, int width, int height, GLuint empty_vao) {
  resize(width, height);
  glDisable(GL_DEPTH_TEST);
  glDisable(GL_BLEND);
  const auto n = levels_.size();
  auto constraint = [&](std::size_t i) { return i == 0 ? input : levels_[i].constraint.texture.id(); };
  restrict_.use();
  restrict_.set("u_fine", 0);
  for (std::size_t i = 1; i < n; ++i) {
    levels_[i].constraint.bind();
    glBindTextureUnit(0, constraint(i - 1));
    draw_fullscreen(empty_vao);
  }
  GLuint coarse = 0;
  for (std::size_t j = n; j-- > 0;) {
    Level& l = levels_[j];
    interp_.use();
    interp_.set("u_constraint", 0);
    interp_.set("u_coarse", 1);
    l.a.bind();
    glBindTextureUnit(0, constraint(j));
    // The coarsest level has nothing coarser: its holes start at 0 (the
    // constraint texture is 0 there).
    glBindTextureUnit(1, coarse ? coarse : constraint(j));
    draw_fullscreen(empty_vao);
    jacobi_.use();
    jacobi_.set("u_constraint", 0);
    jacobi_.set("u_solution", 1);
    const Target* src = &l.a;
    const Target* dst = &l.b;
    for (int s = 0; s < sweeps(j); ++s) {
      dst->bind();
      glBindTextureUnit(0, constraint(j));
      glBindTextureUnit(1, src->texture.id());
      draw_fullscreen(empty_vao);
      std::swap(src, dst);
    }
    coarse = src->texture.id();
  }
  result_ = coarse;
  glBindVertexArray(0);
  gl::check("hole filling");
}

GLuint HoleFiller::result() const { return result_; }

}  // namespace ibrflow::render_ibr::detail
