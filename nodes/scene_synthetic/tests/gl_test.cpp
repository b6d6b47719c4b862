// ibrflow::gl on its own: headless context, a triangle read back, shader
// errors, the render thread.
#include "ibrflow/gl/framebuffer.h"
#include "ibrflow/gl/program.h"
#include "ibrflow/gl/render_thread.h"

#include <gtest/gtest.h>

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

TEST(Gl, FramebufferLargerThanTheGlAllowsIsRefused) {
  RenderThread rt;
  const int too_big = rt.info().max_renderbuffer_size + 1;
  EXPECT_THROW(rt.run([&] { Framebuffer f(too_big, 4, {PixelFormat::RGBA8}); }), GlError);
}
