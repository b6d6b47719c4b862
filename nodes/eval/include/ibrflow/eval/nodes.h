// The evaluation node family:
//   ibr.eval.metrics  renders, reference [, truth] -> metrics   quality, coverage, timing,
//                                                              depth error, per-material PSNR,
//                                                              error heat maps
//   ibr.eval.report   metrics[] [, renders[], labels, reference] -> report
//                                                              report.json, report.csv, report.html
#pragma once

#include "ibrflow/registry.h"

namespace ibrflow {

void register_eval_nodes(Registry& registry);

namespace eval {
NodeType metrics_node();
NodeType report_node();
}  // namespace eval

}  // namespace ibrflow
