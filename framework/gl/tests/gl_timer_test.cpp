// gl::GpuTimer on the headless context: GL_TIME_ELAPSED queries around
// draws of known cost. Its own binary, run alone (RUN_SERIAL): on llvmpipe
// the GPU is the CPU cores, and a test beside it would blur the figures.
#include "ibrflow/gl/framebuffer.h"
#include "ibrflow/gl/program.h"
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/gl/timer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <stdexcept>
#include <vector>

using namespace ibrflow::gl;

namespace {

// A draw of known cost: every fragment of a 256x256 target loops `u_n` times.
const char* kFullVs = R"(#version 450 core
void main() {
  const vec2 p[3] = vec2[3](vec2(-1.0, -1.0), vec2(3.0, -1.0), vec2(-1.0, 3.0));
  gl_Position = vec4(p[gl_VertexID], 0.5, 1.0);
}
)";
const char* kCostFs = R"(#version 450 core
uniform int u_n;
layout(location = 0) out vec4 o_colour;
void main() {
  float a = gl_FragCoord.x * 1e-3;
  for (int i = 0; i < u_n; ++i) a = fract(sin(a * 12.9898 + float(i)) * 43758.5453);
  o_colour = vec4(a, 0.0, 0.0, 1.0);
}
)";

}  // namespace

TEST(GpuTimer, QueriesMeasureTheCostOfTheDrawsTheyEnclose) {
  RenderThread rt;
  rt.run([] {
    Framebuffer fbo(256, 256, {PixelFormat::RGBA8}, false);
    Program prog("cost", {{Stage::Vertex, kFullVs}, {Stage::Fragment, kCostFs}});
    const Object vao = make_vertex_array();
    fbo.bind();
    prog.use();
    prog.set("u_n", 300);
    glBindVertexArray(vao.id());
    // Blended, so every draw shades every fragment: llvmpipe drops the work
    // of an opaque draw that a later opaque one covers whole.
    glEnable(GL_BLEND);
    glBlendFunc(GL_ONE, GL_ONE);
    GpuTimer timer;
    // Warm-up: shader compilation on first use must not land in a query.
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glFinish();
    std::vector<double> submit_ms;
    for (int draws : {1, 32, 1, 32}) {
      const auto w0 = std::chrono::steady_clock::now();
      timer.begin();
      for (int d = 0; d < draws; ++d) glDrawArrays(GL_TRIANGLES, 0, 3);
      timer.end();
      submit_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - w0).count());
    }
    EXPECT_EQ(timer.pending(), 4u);
    const std::vector<double> ms = timer.take_ms();
    check("timing draws");
    ASSERT_EQ(ms.size(), 4u);
    EXPECT_EQ(timer.pending(), 0u);
    std::printf("[gl timer] 1 draw %.3f / %.3f ms, 32 draws %.3f / %.3f ms (submitted in %.3f ms)\n", ms[0], ms[2],
                ms[1], ms[3], submit_ms[1]);
    for (double v : ms) EXPECT_GT(v, 0.0);
    // 32 times the work takes clearly longer than once. Not 32x: llvmpipe's
    // query spans its rasteriser threads' first to last tile, which other
    // processes on the cores stretch by tens of ms whatever the work
    // (measured: 13-29 ms for one draw and 123-139 ms for 32 alone; 55-63 and
    // 166-174 ms with another test beside it).
    EXPECT_GT(std::min(ms[1], ms[3]), 1.5 * std::max(ms[0], ms[2])) << ms[0] << " " << ms[1];
    // The GL's time, not the CPU's: issuing the draws takes a fraction of
    // executing them (the old wall-time-to-glFinish figure would not tell).
    EXPECT_LT(submit_ms[1], 0.5 * ms[1]) << submit_ms[1] << " " << ms[1];
    // The pool is reused and nesting is refused.
    timer.begin();
    EXPECT_THROW(timer.begin(), std::logic_error);
    EXPECT_THROW(timer.take_ms(), std::logic_error);
    timer.end();
    EXPECT_EQ(timer.take_ms().size(), 1u);
    EXPECT_THROW(timer.end(), std::logic_error);
    glDisable(GL_BLEND);
    glBindVertexArray(0);
  });
}
