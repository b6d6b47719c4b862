#include "ibrflow/scene_synthetic/render.h"

#include "ibrflow/gl/framebuffer.h"
#include "ibrflow/gl/program.h"
#include "ibrflow/gl/render_thread.h"
#include "shaders.h"

#include <cstddef>
#include <optional>
#include <string>

namespace ibrflow::scene_synthetic {

namespace {

// Near clipping plane in scene units: nothing of the street is closer to a
// camera, and reversed Z keeps depth precision at any distance beyond it.
constexpr float kNear = 0.02f;

enum Attachment { kColour = 0, kDepth = 1, kNormal = 2, kMaterialId = 3 };

struct DrawPart {
  gl::Object vao, vbo, ebo;
  GLsizei count = 0;
  GLuint texture = 0;
  std::uint8_t material = 0;
  std::uint16_t instance = 0;
  Shading shading = Shading::kDiffuse;
};

std::string stage(const char* body) { return std::string(shaders::kCommon) + body; }

}  // namespace

struct Renderer::Gpu {
  gl::ContextInfo info;
  gl::Program scene, sky;
  std::vector<gl::Object> textures;
  gl::Object white;
  std::vector<DrawPart> parts;
  gl::Object empty_vao;  // core profile draws need a bound VAO, even without attributes
  std::optional<gl::Framebuffer> fbo;
  Lighting light;

  explicit Gpu(const SceneModel& m, gl::ContextInfo ctx_info) : info(std::move(ctx_info)), light(m.lighting) {
    const std::string sv = stage(shaders::kSceneVertex), sf = stage(shaders::kSceneFragment);
    const std::string kv = stage(shaders::kSkyVertex), kf = stage(shaders::kSkyFragment);
    scene = gl::Program("synthetic scene", {{gl::Stage::Vertex, sv}, {gl::Stage::Fragment, sf}});
    sky = gl::Program("synthetic sky", {{gl::Stage::Vertex, kv}, {gl::Stage::Fragment, kf}});
    for (const auto& t : m.textures) {
      gl::TextureSpec spec;
      spec.width = t.width;
      spec.height = t.height;
      spec.anisotropy = 8;  // the ground is seen at grazing angles
      textures.push_back(gl::make_texture(spec, t.rgba.data()));
    }
    const std::uint8_t px[4] = {255, 255, 255, 255};
    gl::TextureSpec one;
    one.width = one.height = 1;
    one.mipmaps = false;
    white = gl::make_texture(one, px);
    for (const auto& p : m.parts) upload(p, m);
    empty_vao = gl::make_vertex_array();
    gl::check("uploading the synthetic scene");
  }

  void upload(const MeshPart& p, const SceneModel& m) {
    if (p.texture >= static_cast<int>(m.textures.size()))
      throw gl::GlError("mesh part '" + p.name + "' names texture " + std::to_string(p.texture) + " of " +
                        std::to_string(m.textures.size()));
    DrawPart d;
    d.vbo = gl::make_buffer(p.vertices.data(), p.vertices.size() * sizeof(Vertex));
    d.ebo = gl::make_buffer(p.indices.data(), p.indices.size() * sizeof(std::uint32_t));
    d.vao = gl::make_vertex_array();
    const GLuint vao = d.vao.id();
    glVertexArrayVertexBuffer(vao, 0, d.vbo.id(), 0, sizeof(Vertex));
    glVertexArrayElementBuffer(vao, d.ebo.id());
    gl::vertex_attrib(vao, 0, 3, GL_FLOAT, offsetof(Vertex, position));
    gl::vertex_attrib(vao, 1, 3, GL_FLOAT, offsetof(Vertex, normal));
    gl::vertex_attrib(vao, 2, 2, GL_FLOAT, offsetof(Vertex, uv));
    gl::vertex_attrib(vao, 3, 3, GL_FLOAT, offsetof(Vertex, colour));
    d.count = static_cast<GLsizei>(p.indices.size());
    d.texture = p.texture >= 0 ? textures[static_cast<std::size_t>(p.texture)].id() : white.id();
    d.material = p.material;
    d.instance = p.instance;
    d.shading = p.shading;
    parts.push_back(std::move(d));
  }

  void set_camera(const gl::Program& prog, const data::Camera& c) const {
    const float intr[4] = {static_cast<float>(c.fx), static_cast<float>(c.fy), static_cast<float>(c.cx),
                           static_cast<float>(c.cy)};
    const float size[2] = {static_cast<float>(c.width), static_cast<float>(c.height)};
    float w2c[16] = {}, c2w[9];
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) {
        w2c[k * 4 + r] = static_cast<float>(c.R(r, k));  // column-major
        c2w[r * 3 + k] = static_cast<float>(c.R(r, k));  // column-major of R^T
      }
      w2c[12 + r] = static_cast<float>(c.t[r]);
    }
    w2c[15] = 1;
    const Eigen::Vector3d eye = c.centre();
    const float e[3] = {static_cast<float>(eye.x()), static_cast<float>(eye.y()), static_cast<float>(eye.z())};
    prog.set_vec4("u_intrinsics", intr);
    prog.set_vec2("u_size", size);
    prog.set_mat3("u_cam_to_world", c2w);
    prog.set_mat4("u_world_to_cam", w2c);
    prog.set_vec3("u_eye", e);
    prog.set("u_near", kNear);
    prog.set("u_env_seed", light.environment_seed);
    prog.set_vec3("u_sun_dir", light.sun_direction.data());
    prog.set_vec3("u_sun", light.sun_colour.data());
    prog.set_vec3("u_sky", light.sky_colour.data());
  }

  void draw(const data::Camera& c) {
    if (!fbo || fbo->width() != c.width || fbo->height() != c.height) {
      fbo.reset();
      fbo.emplace(c.width, c.height,
                  std::vector<gl::PixelFormat>{gl::PixelFormat::RGBA8, gl::PixelFormat::R32F, gl::PixelFormat::RGBA32F,
                                               gl::PixelFormat::R32UI},
                  true);
    }
    fbo->bind();
    fbo->clear(kColour, std::array<float, 4>{0, 0, 0, 1});
    fbo->clear(kDepth, std::array<float, 4>{0, 0, 0, 0});
    fbo->clear(kNormal, std::array<float, 4>{0, 0, 0, 0});
    fbo->clear(kMaterialId, std::array<std::uint32_t, 4>{0, 0, 0, 0});
    fbo->clear_depth(0.0f);  // reversed Z: 0 is infinitely far
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDisable(GL_CULL_FACE);  // two-sided leaves; the y flip also flips winding
    glDisable(GL_BLEND);
    glDisable(GL_DEPTH_TEST);
    glDepthMask(GL_FALSE);
    set_camera(sky, c);
    sky.use();
    glBindVertexArray(empty_vao.id());
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_TRUE);
    set_camera(scene, c);
    scene.use();
    scene.set("u_texture", 0);
    for (const auto& p : parts) {
      if (p.count == 0) continue;
      glBindTextureUnit(0, p.texture);
      scene.set("u_shading", static_cast<int>(p.shading));
      // One integer attachment holds both: the material id and the object.
      scene.set("u_material", static_cast<unsigned>(p.material) | (static_cast<unsigned>(p.instance) << 8));
      glBindVertexArray(p.vao.id());
      glDrawElements(GL_TRIANGLES, p.count, GL_UNSIGNED_INT, nullptr);
    }
    glBindVertexArray(0);
    gl::check("rendering a synthetic view");
  }

  ViewRender read_back(int w, int h) const {
    // Window row v is image row v (see shaders.cpp), so no flip.
    const gl::PixelBuffer colour = fbo->read(kColour), depth = fbo->read(kDepth), normal = fbo->read(kNormal),
                          mat = fbo->read(kMaterialId);
    ViewRender out;
    out.rgb.create(h, w, CV_8UC3);
    out.depth.create(h, w, CV_32F);
    out.normal.create(h, w, CV_32FC3);
    out.material.create(h, w, CV_8U);
    out.instance.create(h, w, CV_16U);
    for (int y = 0; y < h; ++y) {
      auto* rgb = out.rgb.ptr<cv::Vec3b>(y);
      auto* d = out.depth.ptr<float>(y);
      auto* n = out.normal.ptr<cv::Vec3f>(y);
      auto* m = out.material.ptr<std::uint8_t>(y);
      auto* in = out.instance.ptr<std::uint16_t>(y);
      for (int x = 0; x < w; ++x) {
        rgb[x] = {colour.at<std::uint8_t>(x, y, 2), colour.at<std::uint8_t>(x, y, 1), colour.at<std::uint8_t>(x, y, 0)};
        d[x] = depth.at<float>(x, y);
        n[x] = {normal.at<float>(x, y, 0), normal.at<float>(x, y, 1), normal.at<float>(x, y, 2)};
        const std::uint32_t id = mat.at<std::uint32_t>(x, y);
        m[x] = static_cast<std::uint8_t>(id & 0xFFu);
        in[x] = static_cast<std::uint16_t>((id >> 8) & 0xFFFFu);
      }
    }
    return out;
  }
};

Renderer::Renderer(const SceneModel& model, gl::RenderThread* thread)
    : thread_(thread ? thread : &gl::RenderThread::shared()) {
  gpu_ = thread_->run([&] { return std::make_unique<Gpu>(model, thread_->info()); });
}

Renderer::~Renderer() {
  // GL objects must die on the thread whose context made them.
  thread_->run([&] { gpu_.reset(); });
}

ViewRender Renderer::render(const data::Camera& camera) {
  return thread_->run([&] {
    gpu_->draw(camera);
    return gpu_->read_back(camera.width, camera.height);
  });
}

void Renderer::draw(const data::Camera& camera) {
  thread_->run([&] {
    gpu_->draw(camera);
    glFinish();
  });
}

const gl::ContextInfo& Renderer::gl_info() const { return gpu_->info; }

}  // namespace ibrflow::scene_synthetic
