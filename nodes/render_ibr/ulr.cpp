// Unstructured Lumigraph Rendering (Buehler et al. 2001) in SIBR's ulr_v3
// per-pixel form: the proxy's point at each novel pixel is projected into
// every source view, kept where it agrees with that view's own proxy depth,
// and the best k by penalty are blended with weights 1 - p / p_k.
#include "ibrflow/gl/gl.h"
#include "internal.h"
#include "shaders.h"

#include <cstring>
#include <string>

namespace ibrflow::render_ibr::detail {

namespace {

std::string stage(const char* body, bool camera = true) {
  return std::string(shaders::kVersion) + (camera ? shaders::kCamera : "") + body;
}

// std430 layout of UlrCamera in kUlrFragment.
struct GpuCamera {
  float world_to_cam[16];
  float intrinsics[4];
  float centre[4];
};

}  // namespace

struct UlrPass::Impl {
  bool use_mesh = false;
  float near_plane = 1e-3f;
  int cameras = 0, src_w = 0, src_h = 0;
  GLuint empty_vao = 0;
  gl::Program mesh_prog, ulr_prog;
  gl::Object mesh_vao, mesh_vbo, mesh_ebo;
  GLsizei mesh_count = 0;
  gl::Object camera_ssbo, source_depth;
  // Novel-view proxy target.
  int width = 0, height = 0;
  gl::Object proxy_colour, proxy_z, proxy_depth, proxy_fbo;

  void upload_mesh(const data::TriMesh& m) {
    std::vector<float> v;
    v.reserve(m.vertices.size() * 3);
    for (const auto& p : m.vertices)
      for (int a = 0; a < 3; ++a) v.push_back(static_cast<float>(p[a]));
    std::vector<std::uint32_t> idx;
    idx.reserve(m.faces.size() * 3);
    const auto nv = static_cast<int>(m.vertices.size());
    for (const auto& f : m.faces) {
      if (f.minCoeff() < 0 || f.maxCoeff() >= nv) continue;  // a bad face is not drawn
      for (int a = 0; a < 3; ++a) idx.push_back(static_cast<std::uint32_t>(f[a]));
    }
    mesh_vbo = gl::make_buffer(v.data(), v.size() * sizeof(float));
    mesh_ebo = gl::make_buffer(idx.data(), idx.size() * sizeof(std::uint32_t));
    mesh_vao = gl::make_vertex_array();
    glVertexArrayVertexBuffer(mesh_vao.id(), 0, mesh_vbo.id(), 0, 3 * sizeof(float));
    glVertexArrayElementBuffer(mesh_vao.id(), mesh_ebo.id());
    gl::vertex_attrib(mesh_vao.id(), 0, 3, GL_FLOAT, 0);
    mesh_count = static_cast<GLsizei>(idx.size());
  }

  void draw_mesh(const data::Camera& c) const {
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_GREATER);
    glDepthMask(GL_TRUE);
    mesh_prog.use();
    set_camera(mesh_prog, c, near_plane);
    const auto w2c = world_to_camera(c);
    mesh_prog.set_mat4("u_world_to_cam", w2c.data());
    glBindVertexArray(mesh_vao.id());
    if (mesh_count > 0) glDrawElements(GL_TRIANGLES, mesh_count, GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
  }

  // Each source's depth of the mesh, rendered in its own camera.
  void render_source_depths(const std::vector<SourceInput>& sources) {
    gl::Object colour = make_texture_2d(src_w, src_h, GL_RGBA8, GL_NEAREST);
    gl::Object depth = make_texture_2d(src_w, src_h, GL_DEPTH_COMPONENT32F, GL_NEAREST);
    gl::Object fbo = make_framebuffer();
    glNamedFramebufferTexture(fbo.id(), GL_COLOR_ATTACHMENT0, colour.id(), 0);
    glNamedFramebufferTexture(fbo.id(), GL_DEPTH_ATTACHMENT, depth.id(), 0);
    const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glNamedFramebufferDrawBuffers(fbo.id(), 2, bufs);
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo.id());
    glViewport(0, 0, src_w, src_h);
    const float zero[4] = {0, 0, 0, 0};
    const float far_depth = 0;
    for (int i = 0; i < cameras; ++i) {
      glNamedFramebufferTextureLayer(fbo.id(), GL_COLOR_ATTACHMENT1, source_depth.id(), 0, i);
      check_framebuffer(fbo.id(), "ULR source depth");
      glClearNamedFramebufferfv(fbo.id(), GL_COLOR, 0, zero);
      glClearNamedFramebufferfv(fbo.id(), GL_COLOR, 1, zero);
      glClearNamedFramebufferfv(fbo.id(), GL_DEPTH, 0, &far_depth);
      draw_mesh(sources[static_cast<std::size_t>(i)].view.camera);
    }
    glDisable(GL_DEPTH_TEST);
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
    gl::check("rendering the ULR source depths");
  }

  // Each source's own superpixel depths: its FPLAN patches seen from itself
  // are its pixels at their superpixel's median depth.
  void upload_superpixel_depths(const std::vector<SourceInput>& sources) {
    cv::Mat z(src_h, src_w, CV_32F);
    for (int i = 0; i < cameras; ++i) {
      const auto& s = sources[static_cast<std::size_t>(i)];
      const auto n = static_cast<int>(s.view.superpixels.size());
      for (int y = 0; y < src_h; ++y) {
        const auto* id = s.superpixels.ptr<std::int32_t>(y);
        auto* out = z.ptr<float>(y);
        for (int x = 0; x < src_w; ++x) {
          out[x] = 0;
          if (id[x] < 0 || id[x] >= n) continue;
          const auto& p = s.view.superpixels[static_cast<std::size_t>(id[x])].plane;
          if ((p.flags & data::kFrontoValid) && p.median_depth > 0) out[x] = static_cast<float>(p.median_depth);
        }
      }
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      glTextureSubImage3D(source_depth.id(), 0, 0, 0, i, src_w, src_h, 1, GL_RED, GL_FLOAT, z.data);
    }
    gl::check("uploading the ULR superpixel depths");
  }
};

UlrPass::UlrPass(const std::vector<SourceInput>& sources, const data::TriMesh* mesh, Proxy proxy, float near_plane,
                 GLuint empty_vao)
    : impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  m.use_mesh = proxy == Proxy::Mesh && mesh && !mesh->faces.empty();
  m.near_plane = near_plane;
  m.empty_vao = empty_vao;
  m.cameras = static_cast<int>(sources.size());
  m.src_w = sources.at(0).view.camera.width;
  m.src_h = sources.at(0).view.camera.height;
  m.mesh_prog = gl::Program("ulr mesh proxy", {{gl::Stage::Vertex, stage(shaders::kMeshVertex)},
                                               {gl::Stage::Fragment, stage(shaders::kMeshFragment, false)}});
  m.ulr_prog = gl::Program("ulr blend", {{gl::Stage::Vertex, stage(shaders::kFullscreenVertex, false)},
                                         {gl::Stage::Fragment, stage(shaders::kUlrFragment)}});
  std::vector<GpuCamera> cams(sources.size());
  for (std::size_t i = 0; i < sources.size(); ++i) {
    const auto& c = sources[i].view.camera;
    const auto w2c = world_to_camera(c);
    std::memcpy(cams[i].world_to_cam, w2c.data(), sizeof(cams[i].world_to_cam));
    cams[i].intrinsics[0] = static_cast<float>(c.fx);
    cams[i].intrinsics[1] = static_cast<float>(c.fy);
    cams[i].intrinsics[2] = static_cast<float>(c.cx);
    cams[i].intrinsics[3] = static_cast<float>(c.cy);
    const Eigen::Vector3d e = c.centre();
    for (int a = 0; a < 3; ++a) cams[i].centre[a] = static_cast<float>(e[a]);
    cams[i].centre[3] = 1;
  }
  m.camera_ssbo = gl::make_buffer(cams.data(), cams.size() * sizeof(GpuCamera));
  m.source_depth = make_texture_array(m.src_w, m.src_h, m.cameras, GL_R32F, GL_NEAREST);
  if (m.use_mesh) {
    m.upload_mesh(*mesh);
    m.render_source_depths(sources);
  } else {
    m.upload_superpixel_depths(sources);
  }
}

UlrPass::~UlrPass() = default;

bool UlrPass::uses_mesh() const { return impl_->use_mesh; }

void UlrPass::begin_proxy(int width, int height) {
  Impl& m = *impl_;
  if (width != m.width || height != m.height) {
    m.proxy_colour = make_texture_2d(width, height, GL_RGBA16F, GL_NEAREST);
    m.proxy_z = make_texture_2d(width, height, GL_R32F, GL_NEAREST);
    m.proxy_depth = make_texture_2d(width, height, GL_DEPTH_COMPONENT32F, GL_NEAREST);
    m.proxy_fbo = make_framebuffer();
    glNamedFramebufferTexture(m.proxy_fbo.id(), GL_COLOR_ATTACHMENT0, m.proxy_colour.id(), 0);
    glNamedFramebufferTexture(m.proxy_fbo.id(), GL_COLOR_ATTACHMENT1, m.proxy_z.id(), 0);
    glNamedFramebufferTexture(m.proxy_fbo.id(), GL_DEPTH_ATTACHMENT, m.proxy_depth.id(), 0);
    const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
    glNamedFramebufferDrawBuffers(m.proxy_fbo.id(), 2, bufs);
    check_framebuffer(m.proxy_fbo.id(), "ULR proxy");
    m.width = width;
    m.height = height;
  }
  const float zero[4] = {0, 0, 0, 0};
  const float far_depth = 0;
  glClearNamedFramebufferfv(m.proxy_fbo.id(), GL_COLOR, 0, zero);
  glClearNamedFramebufferfv(m.proxy_fbo.id(), GL_COLOR, 1, zero);
  glClearNamedFramebufferfv(m.proxy_fbo.id(), GL_DEPTH, 0, &far_depth);
  glBindFramebuffer(GL_FRAMEBUFFER, m.proxy_fbo.id());
  glViewport(0, 0, width, height);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
}

void UlrPass::draw_mesh_proxy(const data::Camera& novel) { impl_->draw_mesh(novel); }

void UlrPass::blend(const data::Camera& novel, GLuint images, const Target& out, const RenderOptions& o) {
  Impl& m = *impl_;
  out.bind();
  glDisable(GL_DEPTH_TEST);
  m.ulr_prog.use();
  set_camera(m.ulr_prog, novel, m.near_plane);
  const float size[2] = {static_cast<float>(m.src_w), static_cast<float>(m.src_h)};
  m.ulr_prog.set("u_cameras", m.cameras);
  m.ulr_prog.set("u_k", std::clamp(o.views, 1, 8));
  m.ulr_prog.set("u_proxy", 0);
  m.ulr_prog.set("u_images", 1);
  m.ulr_prog.set("u_source_depth", 2);
  m.ulr_prog.set_vec2("u_source_size", size);
  m.ulr_prog.set("u_epsilon", static_cast<float>(o.depth_epsilon));
  glBindTextureUnit(0, m.proxy_z.id());
  glBindTextureUnit(1, images);
  glBindTextureUnit(2, m.source_depth.id());
  glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 0, m.camera_ssbo.id());
  draw_fullscreen(m.empty_vao);
  glBindVertexArray(0);
  gl::check("ULR blend");
}

}  // namespace ibrflow::render_ibr::detail
