// The evaluation node family:
//   ibr.eval.metrics  renders, reference [, truth, training] -> metrics
//                                                              quality (raw and colour-fitted),
//                                                              coverage, timing, depth error,
//                                                              per-material PSNR, interpolated /
//                                                              extrapolated views, training-view
//                                                              counts, error and seen maps
//   ibr.eval.report   metrics[] [, renders[], labels, reference] -> report
//                                                              report.json, report.csv, report.html
//   ibr.eval.seeds    (param: a sweep.json over seeds)       -> report
//                                                              mean and std per method over the seeds
#pragma once

#include "ibrflow/param_table.h"
#include "ibrflow/registry.h"

#include <string>

namespace ibrflow {

void register_eval_nodes(Registry& registry);

namespace eval {
struct MetricsOptions {
  double heat_max = 64.0;             // grey levels shown as the hottest colour (error_heat_map)
  int color_fit_min_pixels = 64;      // fewer covered pixels: the colour fit is the identity
  double splat_px = 0;                // disc radius of splatted points; 0: image width / 100, at least 2
  double occlusion_tolerance = 0.05;  // fraction of depth a point may lie behind a training surface
};
struct ReportOptions {
  std::string scene_name;           // empty: the reference scene's source, else the metrics'
  std::string tuning;               // which seeds or scenes tuned the defaults, for the reader
  int strip_width = 320;            // px
  bool allow_mixed_timing = false;  // keep (and flag) frame times of different runs instead of failing
};
struct SeedsOptions {
  std::string sweep;                // sweep.json of an ibrflow sweep over seeds
  std::string sweep_name = "seed";  // the sweep whose values label the configurations
  std::string report_node = "report";
  std::string tuning;
  bool allow_mixed_timing = false;
};
// Each node's params, bound once to its options struct's fields.
const ParamTable<MetricsOptions>& metrics_params();
const ParamTable<ReportOptions>& report_params();
const ParamTable<SeedsOptions>& seeds_params();

NodeType metrics_node();
NodeType report_node();
NodeType seeds_node();
}  // namespace eval

}  // namespace ibrflow
