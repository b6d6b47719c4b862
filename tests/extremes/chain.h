// The real selective-IBR chain on constructed worlds, and the checks every
// extreme case must pass: each node either fails with a message naming what
// is wrong, or writes finite depths, planes, labels and log-likelihoods, and
// images that decode without NaN.
#pragma once

#include "world.h"

#include "ibrflow/data/labels.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/data/renders.h"
#include "ibrflow/data/superpixels.h"
#include "ibrflow/depth_samples/nodes.h"
#include "ibrflow/depth_synthesis/nodes.h"
#include "ibrflow/eval/nodes.h"
#include "ibrflow/planes/nodes.h"
#include "ibrflow/render_ibr/nodes.h"
#include "ibrflow/segment_slic/nodes.h"
#include "ibrflow/select_bayes/nodes.h"
#include "ibrflow_test/runtime.h"

#include <gtest/gtest.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace ibrflow::extremes {

inline const std::vector<std::string> kRenderers = {"fplan", "plan", "swarp", "selective", "ulr"};

using SpecFn = std::function<WorldSpec()>;

// "test.world": a constructed world as a training scene and novel cameras
// with their true images. The spec comes from the test, by name.
inline NodeType world_node(std::map<std::string, SpecFn> specs) {
  std::vector<std::string> names;
  for (const auto& [k, v] : specs) names.push_back(k);
  return NodeTypeBuilder("test.world", 1)
      .doc("constructed textured planes, cameras, points and novel cameras")
      .output("scene", DataType::Scene, "training views with points and tracks")
      .output("novel", DataType::Scene, "cameras to render with their true images")
      .param_enum("case", names.front(), names, "which world")
      .run([specs](NodeContext& ctx) {
        const Built b = build(specs.at(ctx.param<std::string>("case"))());
        data::write_scene(ctx.output("scene"), b.scene, b.images);
        data::write_scene(ctx.output("novel"), b.novel, b.novel_images);
      })
      .build();
}

inline void register_chain(Registry& r) {
  register_segment_slic_nodes(r);
  register_depth_samples_nodes(r);
  register_depth_synthesis_nodes(r);
  register_planes_nodes(r);
  register_select_bayes_nodes(r);
  register_render_ibr_nodes(r);
  register_eval_nodes(r);
}

// slic -> samples -> synthesis -> planes -> bayes -> every renderer ->
// metrics, fed by `scene` and `novel` ("node.port") of nodes already in g.
inline void add_chain(Graph& g, const std::string& scene, const std::string& novel, int superpixels = 40) {
  using test::link;
  using test::node;
  g.nodes.push_back(node("slic", "ibr.segment.slic", {{"count", superpixels}}));
  g.nodes.push_back(node("samples", "ibr.depth.samples", {{"use_mesh", false}}));
  g.nodes.push_back(node("syn", "ibr.depth.synthesis"));
  g.nodes.push_back(node("planes", "ibr.geometry.planes"));
  g.nodes.push_back(node("bayes", "ibr.select.bayes"));
  std::vector<std::string> links = {scene + " -> slic.scene",
                                    scene + " -> samples.scene",
                                    "slic.superpixels -> samples.superpixels",
                                    scene + " -> syn.scene",
                                    "slic.superpixels -> syn.superpixels",
                                    "samples.depth_samples -> syn.depth_samples",
                                    scene + " -> planes.scene",
                                    "slic.superpixels -> planes.superpixels",
                                    "syn.depth_samples -> planes.depth_samples",
                                    scene + " -> bayes.scene",
                                    "slic.superpixels -> bayes.superpixels",
                                    "syn.depth_samples -> bayes.depth_samples",
                                    "planes.planes -> bayes.planes"};
  for (const std::string& m : kRenderers) {
    g.nodes.push_back(node(m, "ibr.render." + m, {{"timing_frames", 0}, {"warmup", 0}}));
    g.nodes.push_back(node("metrics_" + m, "ibr.eval.metrics"));
    for (const char* in : {"scene", "superpixels", "depth_samples", "planes"}) {
      const std::string from = std::string(in) == "scene"         ? scene
                               : std::string(in) == "superpixels" ? "slic.superpixels"
                               : std::string(in) == "planes"      ? "planes.planes"
                                                                  : "syn.depth_samples";
      links.push_back(from + " -> " + m + "." + in);
    }
    links.push_back(novel + " -> " + m + ".cameras");
    if (m == "selective") links.push_back("bayes.labels -> selective.labels");
    links.push_back(m + ".renders -> metrics_" + m + ".renders");
    links.push_back(novel + " -> metrics_" + m + ".reference");
  }
  for (const auto& l : links) g.links.push_back(link(l));
}

inline Graph world_graph(const test::Runtime& rt, const std::string& which, int superpixels = 40) {
  Graph g;
  g.id = "extremes";
  g.base_dir = rt.dir();
  g.nodes.push_back(test::node("src", "test.world", {{"case", which}}));
  add_chain(g, "src.scene", "src.novel", superpixels);
  return g;
}

// The error of a failed node ("" when it did not fail).
inline std::string error_of(const RunResult& r, const std::string& node) {
  const NodeStats* s = r.find(node);
  return s && s->state == NodeState::Failed ? s->error : std::string();
}

inline std::string failures(const RunResult& r) {
  std::string out;
  for (const auto& s : r.nodes)
    if (s.state == NodeState::Failed) out += s.node + ": " + s.error + "\n";
  return out;
}

inline bool finite(double v) { return std::isfinite(v); }

inline void expect_finite_superpixels(const Artifact& a) {
  for (int i = 0; i < data::superpixel_view_count(a); ++i) {
    const data::SuperpixelView v = data::read_superpixel_view(a, i);  // checks ids
    ASSERT_FALSE(v.superpixels.empty()) << v.name;
    for (const auto& s : v.superpixels) {
      EXPECT_TRUE(s.centroid.allFinite() && s.mean_lab.allFinite()) << v.name << " superpixel " << s.id;
      for (float h : s.hist) ASSERT_TRUE(std::isfinite(h)) << v.name << " superpixel " << s.id;
    }
  }
}

// Returns the number of samples.
inline std::size_t expect_finite_samples(const Artifact& a) {
  std::size_t n = 0;
  for (const auto& v : data::read_depth_samples(a))
    for (const auto& s : v.samples) {
      ++n;
      EXPECT_TRUE(s.xy.allFinite() && finite(s.depth) && s.depth > 0 && finite(s.weight))
          << v.name << " sample at " << s.xy.transpose() << " depth " << s.depth;
    }
  return n;
}

// Returns the number of valid planes.
inline int expect_finite_planes(const Artifact& a) {
  int valid = 0;
  for (const auto& v : data::read_planes(a))
    for (std::size_t k = 0; k < v.planes.size(); ++k) {
      const auto& p = v.planes[k];
      EXPECT_TRUE(p.n.allFinite() && finite(p.d) && finite(p.median_depth) && finite(p.stability))
          << v.name << " superpixel " << k;
      if (p.flags & data::kPlaneValid) {
        ++valid;
        EXPECT_NEAR(p.n.norm(), 1.0, 1e-6) << v.name << " superpixel " << k;
      }
    }
  return valid;
}

// Returns the number of labelled superpixels (label != none).
inline int expect_finite_labels(const Artifact& a) {
  int labelled = 0;
  for (const auto& v : data::read_labels(a))
    for (std::size_t k = 0; k < v.labels.size(); ++k) {
      const auto& l = v.labels[k];
      EXPECT_TRUE(finite(l.probability) && l.probability >= 0 && l.probability <= 1)
          << v.name << " superpixel " << k << " p " << l.probability;
      for (double ll : l.log_likelihood) EXPECT_TRUE(finite(ll)) << v.name << " superpixel " << k;
      labelled += l.label != data::kLabelNone;
    }
  return labelled;
}

// Decoded frames of the right size; returns the mean coverage (0..1).
inline double expect_decoded_renders(const Artifact& a, const data::Scene& novel) {
  const data::RendersInfo info = data::read_renders(a);
  EXPECT_EQ(info.frames.size(), novel.cameras.size()) << info.method;
  double covered = 0;
  for (std::size_t i = 0; i < info.frames.size(); ++i) {
    const auto& f = info.frames[i];
    EXPECT_EQ(f.image.type(), CV_8UC3) << info.method;
    EXPECT_EQ(f.image.cols, novel.cameras[i].width) << info.method;
    EXPECT_EQ(f.image.rows, novel.cameras[i].height) << info.method;
    if (!f.depth.empty()) {
      EXPECT_TRUE(cv::checkRange(f.depth)) << info.method << " depth";
    }
    if (!f.coverage.empty())
      covered += static_cast<double>(cv::countNonZero(f.coverage)) / static_cast<double>(f.coverage.total());
  }
  return info.frames.empty() ? 0 : covered / static_cast<double>(info.frames.size());
}

inline void expect_finite_metrics(const Artifact& a) {
  const data::Metrics m = data::read_metrics(a);
  for (const auto& [k, v] : m.values) EXPECT_TRUE(finite(v)) << k << " = " << v;
  for (const auto& [name, t] : m.tables)
    for (const auto& row : t.rows)
      for (std::size_t c = 0; c < row.size(); ++c)
        if (row[c].is_number()) {
          EXPECT_TRUE(finite(row[c].get<double>())) << name << "." << t.columns[c];
        }
}

// Every output of every finished node of the chain is finite; returns the
// renderers' mean coverage by name.
inline std::map<std::string, double> expect_finite_chain(test::Runtime& rt, const RunResult& r,
                                                         const std::string& novel_node = "src") {
  std::map<std::string, double> coverage;
  auto done = [&](const std::string& n) {
    const NodeStats* s = r.find(n);
    return s && (s->state == NodeState::Done || s->state == NodeState::Cached);
  };
  if (done("slic")) expect_finite_superpixels(rt.output(r, "slic", "superpixels"));
  if (done("samples")) expect_finite_samples(rt.output(r, "samples", "depth_samples"));
  if (done("syn")) expect_finite_samples(rt.output(r, "syn", "depth_samples"));
  if (done("planes")) expect_finite_planes(rt.output(r, "planes", "planes"));
  if (done("bayes")) expect_finite_labels(rt.output(r, "bayes", "labels"));
  const data::Scene novel = data::read_scene(rt.output(r, novel_node, "novel"));
  for (const std::string& m : kRenderers) {
    if (done(m)) coverage[m] = expect_decoded_renders(rt.output(r, m, "renders"), novel);
    if (done("metrics_" + m)) expect_finite_metrics(rt.output(r, "metrics_" + m, "metrics"));
  }
  return coverage;
}

}  // namespace ibrflow::extremes
