// ibrflow::gl on its own: headless context, a triangle read back, shader
// errors, the render thread.
#include "ibrflow/gl/framebuffer.h"
#include "ibrflow/gl/program.h"
#include "ibrflow/gl/render_thread.h"
#include "ibrflow/gl/timer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <mutex>
#include <set>
#include <thread>

using namespace ibrflow::gl;

namespace {

const char* kTriVs = R"(#version 450 core
void main() {
  // Covers the left half of the window: x in [-1, 0].
  const vec2 p[3] = vec2[3](vec2(0.0, -1.0), vec2(0.0, 3.0), vec2(-3.0, -1.0));
  gl_Position = vec4(p[gl_VertexID], 0.5, 1.0);
}
)";
const char* kTriFs = R"(#version 450 core
layout(location = 0) out vec4 o_colour;
layout(location = 1) out float o_value;
layout(location = 2) out uint o_id;
void main() {
  o_colour = vec4(1.0, 0.5, 0.0, 1.0);
  o_value = gl_FragCoord.x * 0.25 + gl_FragCoord.y * 10.0;
  o_id = 42u;
}
)";

}  // namespace

TEST(Gl, HeadlessContextReportsItsVersion) {
  Context ctx = Context::create();
  ASSERT_TRUE(ctx.valid());
  const ContextInfo& i = ctx.info();
  std::printf("[gl] %s\n", i.summary().c_str());
  ::testing::Test::RecordProperty("gl_version", i.gl_version);
  ::testing::Test::RecordProperty("gl_renderer", i.gl_renderer);
  EXPECT_NE(i.gl_version.find("4."), std::string::npos) << i.gl_version;
  EXPECT_GE(i.max_renderbuffer_size, 4096);
  ctx.make_current();
  EXPECT_TRUE(ctx.is_current());
  GLint major = 0;
  glGetIntegerv(GL_MAJOR_VERSION, &major);
  EXPECT_GE(major, 4);
  ctx.release();
  EXPECT_FALSE(ctx.is_current());
}

TEST(Gl, OlderVersionIsRefusedClearly) {
  ContextOptions o;
  o.major = 3;
  o.minor = 3;
  try {
    Context::create(o);
    FAIL() << "expected GlError";
  } catch (const GlError& e) {
    EXPECT_NE(std::string(e.what()).find("4.5"), std::string::npos) << e.what();
  }
}

TEST(Gl, TriangleReadsBackIntoEveryAttachment) {
  RenderThread rt;
  rt.run([] {
    Framebuffer fbo(8, 4, {PixelFormat::RGBA8, PixelFormat::R32F, PixelFormat::R8UI}, true);
    Program prog("triangle", {{Stage::Vertex, kTriVs}, {Stage::Fragment, kTriFs}});
    const Object vao = make_vertex_array();
    fbo.bind();
    fbo.clear(0, std::array<float, 4>{0, 0, 1, 1});
    fbo.clear(1, std::array<float, 4>{-1, 0, 0, 0});
    fbo.clear(2, std::array<std::uint32_t, 4>{7, 0, 0, 0});
    fbo.clear_depth(1.0f);
    glEnable(GL_DEPTH_TEST);
    prog.use();
    glBindVertexArray(vao.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    check("drawing the test triangle");
    const PixelBuffer c = fbo.read(0), v = fbo.read(1), id = fbo.read(2);
    for (int y = 0; y < 4; ++y)
      for (int x = 0; x < 8; ++x) {
        const bool in = x < 4;
        EXPECT_EQ(c.at<std::uint8_t>(x, y, 0), in ? 255 : 0) << x << "," << y;
        EXPECT_EQ(c.at<std::uint8_t>(x, y, 1), in ? 128 : 0);  // 0.5 rounds to 128
        EXPECT_EQ(c.at<std::uint8_t>(x, y, 2), in ? 0 : 255);
        EXPECT_FLOAT_EQ(v.at<float>(x, y), in ? (x + 0.5f) * 0.25f + (y + 0.5f) * 10 : -1.0f);
        EXPECT_EQ(id.at<std::uint8_t>(x, y), in ? 42 : 7);
      }
    // Flipped rows put window row 0 last.
    const PixelBuffer f = fbo.read(1, true);
    EXPECT_FLOAT_EQ(f.at<float>(0, 3), v.at<float>(0, 0));
    EXPECT_FLOAT_EQ(f.at<float>(1, 0), v.at<float>(1, 3));
  });
}

TEST(Gl, ShaderErrorsNameTheStageAndCarryTheLog) {
  RenderThread rt;
  try {
    rt.run([] {
      Program p("broken", {{Stage::Vertex, kTriVs}, {Stage::Fragment, "#version 450 core\nvoid main() { nope; }\n"}});
    });
    FAIL() << "expected GlError";
  } catch (const GlError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("program 'broken'"), std::string::npos) << m;
    EXPECT_NE(m.find("fragment shader does not compile"), std::string::npos) << m;
    EXPECT_NE(m.find("nope"), std::string::npos) << m;  // the compiler log
  }
}

TEST(Gl, RenderThreadRunsEveryJobOnItsOwnThread) {
  RenderThread rt;
  std::set<std::thread::id> seen;
  std::mutex m;
  std::vector<std::thread> callers;
  for (int i = 0; i < 4; ++i)
    callers.emplace_back([&] {
      for (int k = 0; k < 10; ++k) {
        const auto id = rt.run([&] {
          EXPECT_NE(glGetString(GL_VERSION), nullptr);  // a context is current
          return std::this_thread::get_id();
        });
        std::lock_guard l(m);
        seen.insert(id);
      }
    });
  for (auto& t : callers) t.join();
  ASSERT_EQ(seen.size(), 1u);
  EXPECT_NE(*seen.begin(), std::this_thread::get_id());
  // Nested run() from a job runs inline instead of deadlocking, and
  // exceptions come back to the caller.
  EXPECT_EQ(rt.run([&] { return rt.run([] { return 5; }); }), 5);
  EXPECT_THROW(rt.run([]() -> int { throw GlError("boom"); }), GlError);
}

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

TEST(Gl, TimerQueriesMeasureTheCostOfTheDrawsTheyEnclose) {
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
    for (int draws : {1, 8, 1, 8}) {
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
    std::printf("[gl timer] 1 draw %.3f / %.3f ms, 8 draws %.3f / %.3f ms (submitted in %.3f ms)\n", ms[0], ms[2],
                ms[1], ms[3], submit_ms[1]);
    for (double v : ms) EXPECT_GT(v, 0.0);
    // Eight times the work takes clearly longer than once. Not 8x: llvmpipe's
    // query spans its rasteriser threads' first to last tile, which other
    // processes on the cores stretch for one draw as much as for eight.
    EXPECT_GT(std::min(ms[1], ms[3]), 1.5 * std::max(ms[0], ms[2])) << ms[0] << " " << ms[1];
    // The GL's time, not the CPU's: issuing eight draws takes a fraction of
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

TEST(Gl, FramebufferLargerThanTheGlAllowsIsRefused) {
  RenderThread rt;
  const int too_big = rt.info().max_renderbuffer_size + 1;
  EXPECT_THROW(rt.run([&] { Framebuffer f(too_big, 4, {PixelFormat::RGBA8}); }), GlError);
}
