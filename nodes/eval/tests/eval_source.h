// A test node writing, from constructed data, what the evaluation nodes read:
// three held-out views (64 x 48, textured), their ground truth (depth 4,
// facade / ground / car columns), one Renders artifact per method run and
// Bayesian labels of two training views.
//
// Each run's render is the reference plus a constant offset on the covered
// pixels (x < 48) and black where uncovered, so its masked PSNR is exactly
// 20 log10(255 / offset). Only SWARP carries depth: the truth times 1.02.
//
// The training scene: cameras on the held-out views' line (x = 0.15, 0.25,
// 0.35; held out at 0.1, 0.2, 0.3), so view_01 lies beyond the training
// views (extrapolated) and view_05, view_09 between them (interpolated), and
// a grid of points on the held-out views' true depth plane (z = 4).
#pragma once

#include "ibrflow/data/labels.h"
#include "ibrflow/data/renders.h"
#include "ibrflow/data/scene.h"
#include "ibrflow/node.h"
#include "ibrflow/scene_synthetic/truth.h"

#include <string>
#include <vector>

namespace ibrflow::test {

inline constexpr int kW = 64, kH = 48, kCovered = 48;
inline const std::vector<std::string> kHeldOut = {"view_01", "view_05", "view_09"};

struct SourceRun {
  const char* port;
  const char* method;
  const char* solver;
  int offset;       // grey levels on covered pixels
  double frame_ms;  // median frame time
};
// PLAN is slower and worse than FPLAN: the only run off the Pareto front.
inline const std::vector<SourceRun> kRuns = {{"fplan", "FPLAN", "", 12, 2.0},
                                             {"plan", "PLAN", "", 14, 3.0},
                                             {"swarp", "SWARP", "per_frame", 4, 20.0},
                                             {"swarp_pre", "SWARP", "prefactored", 5, 8.0},
                                             {"selective", "Selective", "per_frame", 6, 5.0}};

inline data::Camera eval_camera(const std::string& name, double x) {
  data::Camera c;
  c.name = name;
  c.width = kW, c.height = kH;
  c.fx = c.fy = 50;
  c.cx = kW / 2.0, c.cy = kH / 2.0;
  c.t = Eigen::Vector3d(-x, 0, 0);
  return c;
}

inline cv::Mat reference_image(int view) {
  cv::Mat m(kH, kW, CV_8UC3);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x)
      m.at<cv::Vec3b>(y, x) = {static_cast<uchar>(40 + (x * 5 + y * 3 + view * 11) % 150),
                               static_cast<uchar>(60 + (x * y + view) % 120),
                               static_cast<uchar>(30 + ((x / 4 + y / 4) % 2) * 160)};
  return m;
}

inline cv::Mat coverage_mask() {
  cv::Mat m = cv::Mat::zeros(kH, kW, CV_8U);
  m.colRange(0, kCovered).setTo(255);
  return m;
}

inline cv::Mat render_image(int view, int offset) {
  cv::Mat m = reference_image(view) + cv::Scalar::all(offset);
  m.colRange(kCovered, kW).setTo(cv::Scalar::all(0));
  return m;
}

// Columns: facade x < 21, ground x < 42, then car paint (top) / window (bottom).
inline cv::Mat material_map() {
  cv::Mat m(kH, kW, CV_8U, cv::Scalar(4));
  m.colRange(0, 21).setTo(1);
  m.colRange(21, 42).setTo(2);
  m(cv::Rect(42, kH / 2, kW - 42, kH / 2)).setTo(5);
  return m;
}

inline constexpr float kTrueDepth = 4.0f;

// `count` training cameras from x = 0.15 in steps of 0.1 (all at 0.15 when
// `coincident`), and the points of the plane z = kTrueDepth.
inline void write_training(ArtifactWriter& out, int count, bool coincident) {
  data::Scene scene;
  scene.format = "synthetic";
  scene.source = "eval test scene";
  std::vector<cv::Mat> images;
  for (int i = 0; i < count; ++i) {
    scene.cameras.push_back(
        eval_camera("train_" + std::to_string(i), coincident ? 0.15 : 0.15 + 0.1 * static_cast<double>(i)));
    images.push_back(reference_image(i));
  }
  for (int y = -30; y <= 30; ++y)
    for (int x = -35; x <= 40; ++x) {
      data::ScenePoint p;
      p.X = Eigen::Vector3d(0.1 * x, 0.1 * y, kTrueDepth);
      scene.points.push_back(p);
    }
  data::write_scene(out, scene, images);
}

inline void write_truth(ArtifactWriter& out, const std::string& drop) {
  scene_synthetic::TruthWriter tw(out);
  // A training view first: truth holds both splits and is matched by name.
  std::vector<std::string> names = {"view_00"};
  for (const auto& n : kHeldOut)
    if (n != drop) names.push_back(n);
  for (std::size_t i = 0; i < names.size(); ++i) {
    scene_synthetic::PathView v;
    v.camera = eval_camera(names[i], 0.1 * static_cast<double>(i));
    v.index = std::stoi(names[i].substr(5));
    v.heldout = i > 0;
    scene_synthetic::ViewRender r;
    r.rgb = cv::Mat::zeros(kH, kW, CV_8UC3);
    r.depth = cv::Mat(kH, kW, CV_32F, cv::Scalar(i > 0 ? kTrueDepth : 1.0f));
    r.normal = cv::Mat::zeros(kH, kW, CV_32FC3);
    r.material = i > 0 ? material_map() : cv::Mat::zeros(kH, kW, CV_8U);
    tw.add(v, i > 0 ? static_cast<int>(i - 1) : 0, r);
  }
  tw.finish("m");
}

inline void write_run(ArtifactWriter& out, const SourceRun& run, const std::string& rename_frame1, bool uncovered) {
  std::vector<data::RenderedFrame> frames;
  for (std::size_t i = 0; i < kHeldOut.size(); ++i) {
    data::RenderedFrame f;
    f.name = i == 1 && !rename_frame1.empty() ? rename_frame1 : kHeldOut[i];
    f.camera = eval_camera(kHeldOut[i], 0.1 * static_cast<double>(i + 1));
    f.image = render_image(static_cast<int>(i), run.offset);
    f.coverage = uncovered ? cv::Mat::zeros(kH, kW, CV_8U) : coverage_mask();
    if (std::string(run.method) == "SWARP" && std::string(run.solver) == "per_frame") {
      f.depth = cv::Mat::zeros(kH, kW, CV_32F);
      f.depth.colRange(0, kCovered).setTo(kTrueDepth * 1.02f);
    }
    f.frame_ms = run.frame_ms;
    frames.push_back(std::move(f));
  }
  data::RenderTiming t;
  t.frames = static_cast<int>(frames.size());
  t.frame_ms_median = t.frame_ms_mean = run.frame_ms;
  t.frame_ms_p95 = 1.5 * run.frame_ms;
  data::write_renders(out, run.method, run.solver, frames, t);
}

// Two training views of four 32 x 24 quadrant superpixels.
inline void write_test_labels(ArtifactWriter& out) {
  cv::Mat ids(kH, kW, CV_32S);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) ids.at<int>(y, x) = (y >= kH / 2) * 2 + (x >= kW / 2);
  std::vector<data::LabelView> views(2);
  const int labels[2][4] = {{0, 1, 2, -1}, {0, 0, 2, 1}};
  for (int v = 0; v < 2; ++v) {
    views[static_cast<std::size_t>(v)].name = "train_" + std::to_string(v);
    for (int k = 0; k < 4; ++k) {
      data::SuperpixelLabel l;
      l.label = labels[v][k];
      l.probability = l.label < 0 ? 0.0 : 0.8;
      views[static_cast<std::size_t>(v)].labels.push_back(l);
    }
  }
  data::write_labels(out, views, {ids, ids});
}

// "rename_frame": the Selective run's second frame gets this name instead;
// "uncovered": Selective's coverage masks are empty; "drop_truth": this
// held-out view has no ground truth.
inline NodeType eval_source_node() {
  NodeTypeBuilder b("test.eval_source", 1);
  b.doc("constructed held-out views, truth, renders of five runs and labels")
      .output("heldout", DataType::Scene, "three held-out views")
      .output("truth", DataType::DepthMaps, "ground truth of a training and the held-out views")
      .output("labels", DataType::Labels, "labels of two training views")
      .output("training", DataType::Scene, "training cameras on the held-out views' line, plane points");
  for (const auto& r : kRuns) b.output(r.port, DataType::Renders, std::string("renders of ") + r.method);
  b.param_string("rename_frame", "", "name of Selective's second frame; empty keeps it");
  b.param_bool("uncovered", false, "Selective covers no pixel");
  b.param_string("drop_truth", "", "held-out view left out of the truth");
  b.param_int("training_views", 3, 1, 10, "", "number of training cameras");
  b.param_bool("coincident_training", false, "every training camera at one centre");
  return b
      .run([](NodeContext& ctx) {
        data::Scene scene;
        scene.format = "synthetic";
        scene.source = "eval test scene";
        std::vector<cv::Mat> images;
        for (std::size_t i = 0; i < kHeldOut.size(); ++i) {
          scene.cameras.push_back(eval_camera(kHeldOut[i], 0.1 * static_cast<double>(i + 1)));
          images.push_back(reference_image(static_cast<int>(i)));
        }
        data::write_scene(ctx.output("heldout"), scene, images);
        write_truth(ctx.output("truth"), ctx.param<std::string>("drop_truth"));
        write_test_labels(ctx.output("labels"));
        write_training(ctx.output("training"), static_cast<int>(ctx.param<long long>("training_views")),
                       ctx.param<bool>("coincident_training"));
        const std::string rename = ctx.param<std::string>("rename_frame");
        for (const auto& r : kRuns) {
          const bool selective = std::string(r.method) == "Selective";
          write_run(ctx.output(r.port), r, selective ? rename : "", selective && ctx.param<bool>("uncovered"));
        }
      })
      .build();
}

}  // namespace ibrflow::test
