// The superpixel renderers: per chosen view a layer of patches (colour,
// weight, novel-camera Z), the per-pixel blend, hole filling and the sRGB
// resolve; ULR shares the blend targets (ulr.cpp).
#include "ibrflow/render_ibr/renderer.h"

#include "ibrflow/gl/gl.h"
#include "ibrflow/gl/timer.h"
#include "internal.h"
#include "shaders.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

namespace ibrflow::render_ibr {

using namespace detail;

namespace {

using Clock = std::chrono::steady_clock;
double ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

std::string stage(const char* body, bool camera = true, const std::string& defines = {}) {
  return std::string(shaders::kVersion) + defines + (camera ? shaders::kCamera : "") + body;
}

void check_source(const SourceInput& s, int i, int width, int height) {
  const auto& c = s.view.camera;
  const std::string who = "source view " + std::to_string(i) + " '" + c.name + "'";
  if (s.image.empty() || s.image.type() != CV_8UC3) throw std::invalid_argument(who + ": image must be 8-bit BGR");
  if (s.image.cols != c.width || s.image.rows != c.height)
    throw std::invalid_argument(who + ": image is " + std::to_string(s.image.cols) + "x" +
                                std::to_string(s.image.rows) + " but the camera is " + std::to_string(c.width) + "x" +
                                std::to_string(c.height));
  if (s.superpixels.type() != CV_32S || s.superpixels.size() != s.image.size())
    throw std::invalid_argument(who + ": superpixel ids must be int32 of the image's size");
  if (c.width != width || c.height != height)
    throw std::invalid_argument(who + " is " + std::to_string(c.width) + "x" + std::to_string(c.height) +
                                " but view 0 is " + std::to_string(width) + "x" + std::to_string(height) +
                                "; all source images must share one size");
  if (!s.labels.empty() && s.labels.size() != s.view.superpixels.size())
    throw std::invalid_argument(who + " has " + std::to_string(s.labels.size()) + " labels for " +
                                std::to_string(s.view.superpixels.size()) + " superpixels");
  if (!(c.fx > 0) || !(c.fy > 0) || !std::isfinite(c.cx) || !std::isfinite(c.cy))
    throw std::invalid_argument(who + ": focal lengths must be positive and finite");
}

// 1 % of the nearest superpixel depth of any view: closer geometry cannot be
// seen from anywhere the sources support, and reversed Z needs no far plane.
float near_plane_of(const std::vector<SourceInput>& sources) {
  double zmin = std::numeric_limits<double>::infinity();
  for (const auto& s : sources)
    for (const auto& sp : s.view.superpixels) {
      if (sp.plane.median_depth > 0) zmin = std::min(zmin, sp.plane.median_depth);
      for (const auto& d : sp.samples)
        if (d.depth > 0) zmin = std::min(zmin, d.depth);
    }
  const double n = std::isfinite(zmin) ? 0.01 * zmin : 1e-3;
  return static_cast<float>(std::max(n, 1e-6));
}

// Per pixel, its own superpixel id and up to 3 others with a pixel within
// `radius`: the ones whose crack-filling ring covers it (-1 pads).
// Precomputed so the fragment shader tests ownership and ring membership
// with one fetch (the layer shader is most of a software-rasterised frame);
// a pixel near more than 3 others (rare at a few px) keeps the first.
cv::Mat pixel_ids(const cv::Mat& ids, double radius) {
  cv::Mat out(ids.size(), CV_32SC4, cv::Scalar::all(-1));
  const int r = static_cast<int>(std::ceil(radius));
  const double r2 = radius * radius;
  for (int y = 0; y < ids.rows; ++y)
    for (int x = 0; x < ids.cols; ++x) {
      const int own = ids.at<std::int32_t>(y, x);
      cv::Vec4i& near = out.at<cv::Vec4i>(y, x);
      near[0] = own;
      int count = 1;
      for (int dy = -r; dy <= r && count < 4; ++dy)
        for (int dx = -r; dx <= r && count < 4; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if (dx * dx + dy * dy > r2 || qx < 0 || qy < 0 || qx >= ids.cols || qy >= ids.rows) continue;
          const int q = ids.at<std::int32_t>(qy, qx);
          if (q == own || q < 0) continue;
          bool seen = false;
          for (int k = 1; k < count; ++k) seen = seen || near[k] == q;
          if (!seen) near[count++] = q;
        }
    }
  return out;
}

// The sRGB transfer function undone, for colours given to linear shaders.
float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

}  // namespace

struct Renderer::Impl {
  RenderOptions options;
  std::vector<SourceInput> sources;
  std::vector<data::Camera> cameras;
  std::optional<data::TriMesh> mesh;
  int src_w = 0, src_h = 0;
  float near_plane = 1e-3f;
  std::array<std::optional<std::vector<std::vector<warp::SwarpSystem>>>, 2> swarp;

  gl::Program layer, blend, resolve;
  gl::Object images, ids, empty_vao, vao, vbo;
  // Per novel size.
  int width = 0, height = 0;
  gl::Object layer_colour, layer_depth, depth_test, layer_fbo;
  Target blended, output;
  std::unique_ptr<HoleFiller> filler;
  std::unique_ptr<UlrPass> ulr;
  GLuint final_linear = 0;
  bool rendered = false;
  bool sync = true;
  gl::GpuTimer timer;

  void upload_sources();
  void ensure_targets(int w, int h);
  const std::vector<std::vector<warp::SwarpSystem>>& systems(warp::Solver s, PrepareStats* stats = nullptr);
  void set_layer_uniforms(int view) const;
  void draw_layers(const data::Camera& novel, const std::vector<int>& views,
                   const std::vector<std::pair<GLint, GLsizei>>& ranges);
  void draw_blend(const data::Camera& novel, const std::vector<int>& views);
  std::vector<std::pair<GLint, GLsizei>> upload(const std::vector<ViewPatches>& patches);
};

void Renderer::Impl::upload_sources() {
  const int n = static_cast<int>(sources.size());
  const int levels = 1 + static_cast<int>(std::floor(std::log2(std::max(src_w, src_h))));
  GLint max_layers = 0;
  glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &max_layers);
  if (n > max_layers)
    throw gl::GlError(std::to_string(n) + " source views; this GL's texture arrays hold " + std::to_string(max_layers));
  GLuint id = 0;
  glCreateTextures(GL_TEXTURE_2D_ARRAY, 1, &id);
  images = gl::Object(gl::ObjectKind::Texture, id);
  // sRGB storage: sampling decodes to linear, so blending is linear.
  glTextureStorage3D(id, levels, GL_SRGB8_ALPHA8, src_w, src_h, n);
  ids = make_texture_array(src_w, src_h, n, GL_RGBA32I, GL_NEAREST);
  std::vector<cv::Mat> packed(static_cast<std::size_t>(n));
  tbb::parallel_for(0, n, [&](int i) {
    packed[static_cast<std::size_t>(i)] =
        pixel_ids(sources[static_cast<std::size_t>(i)].superpixels, options.warp.expand_px);
  });
  std::vector<std::uint8_t> rgba(static_cast<std::size_t>(src_w) * static_cast<std::size_t>(src_h) * 4);
  glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
  for (int i = 0; i < n; ++i) {
    const auto& s = sources[static_cast<std::size_t>(i)];
    std::size_t k = 0;
    for (int y = 0; y < src_h; ++y) {
      const auto* row = s.image.ptr<cv::Vec3b>(y);
      for (int x = 0; x < src_w; ++x) {
        rgba[k++] = row[x][2];
        rgba[k++] = row[x][1];
        rgba[k++] = row[x][0];
        rgba[k++] = 255;
      }
    }
    glTextureSubImage3D(images.id(), 0, 0, 0, i, src_w, src_h, 1, GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    glTextureSubImage3D(ids.id(), 0, 0, 0, i, src_w, src_h, 1, GL_RGBA_INTEGER, GL_INT,
                        packed[static_cast<std::size_t>(i)].data);
  }
  glGenerateTextureMipmap(images.id());
  set_sampling(images.id(), GL_LINEAR);
  glTextureParameteri(images.id(), GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
  gl::check("uploading the source views");
}

void Renderer::Impl::ensure_targets(int w, int h) {
  if (w == width && h == height) return;
  const int k = options.views;
  layer_colour = make_texture_array(w, h, k, GL_RGBA16F, GL_NEAREST);
  layer_depth = make_texture_array(w, h, k, GL_R32F, GL_NEAREST);
  depth_test = make_texture_2d(w, h, GL_DEPTH_COMPONENT32F, GL_NEAREST);
  layer_fbo = make_framebuffer();
  glNamedFramebufferTextureLayer(layer_fbo.id(), GL_COLOR_ATTACHMENT0, layer_colour.id(), 0, 0);
  glNamedFramebufferTextureLayer(layer_fbo.id(), GL_COLOR_ATTACHMENT1, layer_depth.id(), 0, 0);
  glNamedFramebufferTexture(layer_fbo.id(), GL_DEPTH_ATTACHMENT, depth_test.id(), 0);
  const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glNamedFramebufferDrawBuffers(layer_fbo.id(), 2, bufs);
  check_framebuffer(layer_fbo.id(), "view layers");
  blended = make_target(w, h, GL_RGBA32F);
  output = make_target(w, h, GL_RGBA8);
  width = w;
  height = h;
}

const std::vector<std::vector<warp::SwarpSystem>>& Renderer::Impl::systems(warp::Solver s, PrepareStats* stats) {
  auto& slot = swarp[s == warp::Solver::PerFrame ? 0 : 1];
  if (!slot) {
    const auto t0 = Clock::now();
    std::vector<std::vector<warp::SwarpSystem>> all(sources.size());
    std::vector<double> view_ms(sources.size(), 0.0);
    tbb::parallel_for(std::size_t{0}, sources.size(), [&](std::size_t i) {
      const auto v0 = Clock::now();
      all[i] = warp::prepare_swarp(sources[i].view, options.warp, s);
      view_ms[i] = ms(v0, Clock::now());
    });
    slot = std::move(all);
    if (stats) *stats = {ms(t0, Clock::now()), std::move(view_ms)};
  }
  return *slot;
}

std::vector<std::pair<GLint, GLsizei>> Renderer::Impl::upload(const std::vector<ViewPatches>& patches) {
  std::size_t total = 0;
  for (const auto& p : patches) total += p.vertices.size();
  std::vector<DrawVertex> all;
  all.reserve(total);
  std::vector<std::pair<GLint, GLsizei>> ranges;
  for (const auto& p : patches) {
    ranges.emplace_back(static_cast<GLint>(all.size()), static_cast<GLsizei>(p.vertices.size()));
    all.insert(all.end(), p.vertices.begin(), p.vertices.end());
  }
  glNamedBufferData(vbo.id(), static_cast<GLsizeiptr>(std::max<std::size_t>(1, all.size()) * sizeof(DrawVertex)),
                    all.empty() ? nullptr : all.data(), GL_STREAM_DRAW);
  return ranges;
}

void Renderer::Impl::set_layer_uniforms(int view) const {
  const float size[2] = {static_cast<float>(src_w), static_cast<float>(src_h)};
  layer.set("u_images", 0);
  layer.set("u_ids", 1);
  layer.set("u_view", view);
  layer.set_vec2("u_source_size", size);
  layer.set("u_expand", static_cast<float>(options.warp.expand_px));
  layer.set("u_ring_weight", static_cast<float>(options.ring_weight));
  layer.set("u_ring_push", static_cast<float>(options.ring_depth_push));
  layer.set("u_overlay", options.label_overlay ? 1 : 0);
  float colours[3 * warp::kMethods];
  for (int k = 0; k < warp::kMethods; ++k) {
    const cv::Vec3b bgr = data::label_colour(k);
    for (int c = 0; c < 3; ++c) colours[3 * k + c] = srgb_to_linear(bgr[2 - c] / 255.0f);
  }
  glProgramUniform3fv(layer.id(), layer.location("u_method_colour[0]"), warp::kMethods, colours);
}

void Renderer::Impl::draw_layers(const data::Camera& novel, const std::vector<int>& views,
                                 const std::vector<std::pair<GLint, GLsizei>>& ranges) {
  glBindFramebuffer(GL_FRAMEBUFFER, layer_fbo.id());
  glViewport(0, 0, width, height);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_GREATER);
  glDepthMask(GL_TRUE);
  layer.use();
  set_camera(layer, novel, near_plane);
  glBindTextureUnit(0, images.id());
  glBindTextureUnit(1, ids.id());
  glBindVertexArray(vao.id());
  const float zero[4] = {0, 0, 0, 0};
  const float far_depth = 0;  // reversed Z
  for (std::size_t l = 0; l < views.size(); ++l) {
    const auto layer_index = static_cast<GLint>(l);
    glNamedFramebufferTextureLayer(layer_fbo.id(), GL_COLOR_ATTACHMENT0, layer_colour.id(), 0, layer_index);
    glNamedFramebufferTextureLayer(layer_fbo.id(), GL_COLOR_ATTACHMENT1, layer_depth.id(), 0, layer_index);
    glClearNamedFramebufferfv(layer_fbo.id(), GL_COLOR, 0, zero);
    glClearNamedFramebufferfv(layer_fbo.id(), GL_COLOR, 1, zero);
    glClearNamedFramebufferfv(layer_fbo.id(), GL_DEPTH, 0, &far_depth);
    set_layer_uniforms(views[l]);
    if (ranges[l].second > 0) glDrawArrays(GL_TRIANGLES, ranges[l].first, ranges[l].second);
  }
  glBindVertexArray(0);
  glDisable(GL_DEPTH_TEST);
  gl::check("drawing the view layers");
}

void Renderer::Impl::draw_blend(const data::Camera& novel, const std::vector<int>& views) {
  blended.bind();
  glDisable(GL_DEPTH_TEST);
  blend.use();
  set_camera(blend, novel, near_plane);
  std::array<float, 3 * kMaxViews> centres{};
  for (std::size_t l = 0; l < views.size(); ++l) {
    const Eigen::Vector3d c = cameras[static_cast<std::size_t>(views[l])].centre();
    for (int a = 0; a < 3; ++a) centres[3 * l + static_cast<std::size_t>(a)] = static_cast<float>(c[a]);
  }
  glProgramUniform3fv(blend.id(), blend.location("u_centre"), kMaxViews, centres.data());
  blend.set("u_layers", static_cast<int>(views.size()));
  blend.set("u_epsilon", static_cast<float>(options.depth_epsilon));
  blend.set("u_trust", static_cast<float>(options.front_trust));
  blend.set("u_colour", 0);
  blend.set("u_depth", 1);
  glBindTextureUnit(0, layer_colour.id());
  glBindTextureUnit(1, layer_depth.id());
  draw_fullscreen(empty_vao.id());
  gl::check("blending the view layers");
}

Renderer::Renderer(std::vector<SourceInput> sources, const RenderOptions& options, const data::TriMesh* mesh)
    : impl_(std::make_unique<Impl>()) {
  check_options(options);
  Impl& m = *impl_;
  m.options = options;
  m.sources = std::move(sources);
  if (!m.sources.empty()) {
    m.src_w = m.sources[0].view.camera.width;
    m.src_h = m.sources[0].view.camera.height;
  }
  for (std::size_t i = 0; i < m.sources.size(); ++i) {
    check_source(m.sources[i], static_cast<int>(i), m.src_w, m.src_h);
    m.cameras.push_back(m.sources[i].view.camera);
  }
  if (mesh && !mesh->faces.empty()) m.mesh = *mesh;
  m.near_plane = near_plane_of(m.sources);
  m.layer = gl::Program("ibr layer", {{gl::Stage::Vertex, stage(shaders::kLayerVertex)},
                                      {gl::Stage::Fragment, stage(shaders::kLayerFragment, false)}});
  m.blend = gl::Program(
      "ibr blend", {{gl::Stage::Vertex, stage(shaders::kFullscreenVertex, false)},
                    {gl::Stage::Fragment,
                     stage(shaders::kBlendFragment, true, "#define LAYERS " + std::to_string(options.views) + "\n")}});
  m.resolve = gl::Program("ibr resolve", {{gl::Stage::Vertex, stage(shaders::kFullscreenVertex, false)},
                                          {gl::Stage::Fragment, stage(shaders::kResolveFragment, false)}});
  m.filler = std::make_unique<HoleFiller>();
  m.empty_vao = gl::make_vertex_array();
  m.vao = gl::make_vertex_array();
  GLuint b = 0;
  glCreateBuffers(1, &b);
  m.vbo = gl::Object(gl::ObjectKind::Buffer, b);
  glNamedBufferData(b, sizeof(DrawVertex), nullptr, GL_STREAM_DRAW);
  const GLuint vao = m.vao.id();
  glVertexArrayVertexBuffer(vao, 0, b, 0, sizeof(DrawVertex));
  gl::vertex_attrib(vao, 0, 3, GL_FLOAT, offsetof(DrawVertex, target));
  gl::vertex_attrib(vao, 1, 3, GL_FLOAT, offsetof(DrawVertex, source));
  gl::vertex_attrib(vao, 2, 1, GL_FLOAT, offsetof(DrawVertex, weight));
  gl::vertex_attrib(vao, 3, 1, GL_INT, offsetof(DrawVertex, superpixel));
  gl::vertex_attrib(vao, 4, 1, GL_INT, offsetof(DrawVertex, method));
  if (!m.sources.empty()) m.upload_sources();
  gl::check("creating the IBR renderer");
}

Renderer::~Renderer() {
  // Nothing current may name an object about to go: a host that saves and
  // restores GL state around its own drawing (Dear ImGui's backend) would
  // otherwise restore a deleted program (GL_INVALID_VALUE, left pending).
  glUseProgram(0);
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
}

PrepareStats Renderer::prepare(warp::Solver solver) {
  PrepareStats st;
  impl_->systems(solver, &st);
  return st;
}

void Renderer::set_sync(bool wait_for_gl) { impl_->sync = wait_for_gl; }

std::vector<double> Renderer::take_gpu_ms() {
  glFinish();
  return impl_->timer.take_ms();
}

FrameStats Renderer::render(const data::Camera& novel, RenderMethod method, warp::Solver solver) {
  Impl& m = *impl_;
  if (novel.width < 1 || novel.height < 1 || !(novel.fx > 0) || !(novel.fy > 0))
    throw std::invalid_argument("novel camera '" + novel.name + "' has size " + std::to_string(novel.width) + "x" +
                                std::to_string(novel.height) + " and focal lengths " + std::to_string(novel.fx) + ", " +
                                std::to_string(novel.fy) + "; both must be positive");
  FrameStats st;
  const auto t0 = Clock::now();
  st.views = choose_views(m.cameras, novel, m.options.views);
  const bool ulr = method == RenderMethod::ULR;
  if (ulr && !m.ulr && !m.sources.empty())
    m.ulr = std::make_unique<UlrPass>(m.sources, m.mesh ? &*m.mesh : nullptr, m.options.proxy, m.near_plane,
                                      m.empty_vao.id());
  const bool patches_needed = !st.views.empty() && (!ulr || (m.ulr && !m.ulr->uses_mesh()));
  std::vector<ViewPatches> patches(patches_needed ? st.views.size() : 0);
  if (patches_needed) {
    const auto* sys = uses_solver(method) ? &m.systems(solver) : nullptr;
    tbb::parallel_for(std::size_t{0}, patches.size(), [&](std::size_t l) {
      const auto v = static_cast<std::size_t>(st.views[l]);
      patches[l] = build_patches(m.sources[v], sys ? &(*sys)[v] : nullptr, method, novel, m.options);
    });
  }
  for (const auto& p : patches) {
    st.patches += p.patches;
    st.skipped += p.skipped;
    for (int k = 0; k < warp::kMethods; ++k)
      st.by_method[static_cast<std::size_t>(k)] += p.by_method[static_cast<std::size_t>(k)];
  }
  const auto t1 = Clock::now();
  m.ensure_targets(novel.width, novel.height);
  // A synced frame's query is the only one pending when it is read.
  if (m.sync && m.timer.pending() > 0) m.timer.take_ms();
  m.timer.begin();
  glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
  glDisable(GL_BLEND);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);
  const auto ranges = m.upload(patches);
  const auto t2 = Clock::now();
  if (st.views.empty()) {
    const float zero[4] = {0, 0, 0, 0};
    glClearNamedFramebufferfv(m.blended.fbo.id(), GL_COLOR, 0, zero);
  } else if (ulr) {
    m.ulr->begin_proxy(novel.width, novel.height);
    if (m.ulr->uses_mesh()) {
      m.ulr->draw_mesh_proxy(novel);
    } else {
      m.layer.use();
      set_camera(m.layer, novel, m.near_plane);
      glBindTextureUnit(0, m.images.id());
      glBindTextureUnit(1, m.ids.id());
      glBindVertexArray(m.vao.id());
      for (std::size_t l = 0; l < st.views.size(); ++l) {
        m.set_layer_uniforms(st.views[l]);
        if (ranges[l].second > 0) glDrawArrays(GL_TRIANGLES, ranges[l].first, ranges[l].second);
      }
      glBindVertexArray(0);
    }
    glDisable(GL_DEPTH_TEST);
    m.ulr->blend(novel, m.images.id(), m.blended, m.options);
  } else {
    m.draw_layers(novel, st.views, ranges);
    m.draw_blend(novel, st.views);
  }
  m.final_linear = m.blended.texture.id();
  if (m.options.hole_fill) {
    m.filler->run(m.blended.texture.id(), novel.width, novel.height, m.empty_vao.id());
    m.final_linear = m.filler->result();
  }
  m.output.bind();
  m.resolve.use();
  m.resolve.set("u_source", 0);
  glBindTextureUnit(0, m.final_linear);
  draw_fullscreen(m.empty_vao.id());
  glBindVertexArray(0);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  // Leave the GL's default depth convention to whoever draws next (a viewer).
  glClipControl(GL_LOWER_LEFT, GL_NEGATIVE_ONE_TO_ONE);
  m.timer.end();
  const auto t3 = Clock::now();
  if (m.sync) st.gpu_ms = m.timer.take_ms().front();  // waits for the GL
  gl::check("rendering an IBR frame");
  const auto t4 = Clock::now();
  m.rendered = true;
  st.warp_ms = ms(t0, t1);
  st.upload_ms = ms(t1, t2);
  st.submit_ms = ms(t2, t3);
  st.cpu_ms = ms(t0, t3);
  st.frame_ms = ms(t0, t4);
  return st;
}

unsigned Renderer::texture() const { return impl_->rendered ? impl_->output.texture.id() : 0; }
unsigned Renderer::framebuffer() const { return impl_->rendered ? impl_->output.fbo.id() : 0; }
int Renderer::width() const { return impl_->width; }
int Renderer::height() const { return impl_->height; }

Frame Renderer::read() const {
  const Impl& m = *impl_;
  if (!m.rendered) throw std::logic_error("Renderer::read before the first render");
  std::vector<std::uint8_t> px(static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height) * 4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(m.output.texture.id(), 0, GL_RGBA, GL_UNSIGNED_BYTE, static_cast<GLsizei>(px.size()), px.data());
  gl::check("reading back an IBR frame");
  Frame f;
  f.image.create(m.height, m.width, CV_8UC3);
  f.coverage.create(m.height, m.width, CV_8U);
  std::size_t k = 0;
  for (int y = 0; y < m.height; ++y) {
    auto* rgb = f.image.ptr<cv::Vec3b>(y);
    auto* cov = f.coverage.ptr<std::uint8_t>(y);
    for (int x = 0; x < m.width; ++x, k += 4) {
      rgb[x] = {px[k + 2], px[k + 1], px[k]};
      cov[x] = px[k + 3] > 127 ? 255 : 0;
    }
  }
  return f;
}

cv::Mat Renderer::read_linear() const {
  const Impl& m = *impl_;
  if (!m.rendered) throw std::logic_error("Renderer::read_linear before the first render");
  cv::Mat out(m.height, m.width, CV_32FC4);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glGetTextureImage(m.final_linear, 0, GL_RGBA, GL_FLOAT, static_cast<GLsizei>(out.total() * out.elemSize()), out.data);
  gl::check("reading back a linear IBR frame");
  return out;
}

const RenderOptions& Renderer::options() const { return impl_->options; }
void Renderer::set_hole_fill(bool on) { impl_->options.hole_fill = on; }
void Renderer::set_label_overlay(bool on) { impl_->options.label_overlay = on; }
int Renderer::source_count() const { return static_cast<int>(impl_->sources.size()); }
const data::Camera& Renderer::source_camera(int i) const { return impl_->cameras.at(static_cast<std::size_t>(i)); }
bool Renderer::has_mesh() const { return impl_->mesh.has_value(); }

}  // namespace ibrflow::render_ibr
