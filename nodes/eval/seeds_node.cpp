// ibr.eval.seeds: the benchmark over several seeds (or scenes) as one report.
// Defaults are tuned on some seeds and must be judged on others (issue 13):
// a sweep over evaluation seeds (ibrflow sweep) writes one report per seed;
// this node reads them through the sweep's sweep.json and gives each method's
// figures as mean and sample std, and the paired difference of Selective and
// the best single method per seed, with its spread.
#include "ibrflow/eval/encode.h"
#include "ibrflow/eval/nodes.h"
#include "ibrflow/eval/report.h"

#include "ibrflow/json_io.h"
#include "ibrflow/provenance.h"
#include "ibrflow/sweep.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <map>
#include <set>

namespace ibrflow::eval {
namespace {

namespace fs = std::filesystem;

struct SeedReport {
  sorted_json label;  // the configuration's value of the named sweep (the seed)
  sorted_json report;
  fs::path file;
};

fs::path report_file(const fs::path& config_dir, const std::string& node) {
  return config_dir / node / "report" / "report.json";
}

// Every report.json of the sweep's configurations, for the cache key.
std::vector<fs::path> sweep_reports(const fs::path& sweep_json) {
  std::vector<fs::path> out;
  try {
    const json s = read_json_file(sweep_json);
    for (const auto& c : s.at("configurations")) {
      const fs::path dir = c.at("dir").get<std::string>();
      std::error_code ec;
      for (const auto& e : fs::directory_iterator(dir, ec))
        if (fs::is_regular_file(e.path() / "report" / "report.json"))
          out.push_back(e.path() / "report" / "report.json");
    }
  } catch (const std::exception&) {
    // An unreadable sweep.json is reported by the node when it runs.
  }
  return out;
}

std::vector<SeedReport> read_seed_reports(const fs::path& file, const SeedsOptions& o) {
  json s;
  try {
    s = read_json_file(file);
  } catch (const std::exception& e) {
    throw NodeError("param 'sweep': " + std::string(e.what()));
  }
  if (!s.contains("configurations") || !s["configurations"].is_array())
    throw NodeError("param 'sweep': '" + file.string() + "' has no 'configurations' (is it an ibrflow sweep.json?)");
  std::vector<SeedReport> out;
  for (const auto& c : s["configurations"]) {
    if (!c.value("ok", false)) continue;  // a failed configuration has no figures
    const fs::path dir = c.value("dir", std::string());
    const json& values = c.contains("values") ? c["values"] : json::object();
    if (!values.contains(o.sweep_name))
      throw NodeError("param 'sweep_name': configuration " + c.value("dir", std::string("?")) + " of '" +
                      file.string() + "' has no sweep '" + o.sweep_name + "' (values " + values.dump() + ")");
    const fs::path rf = report_file(dir, o.report_node);
    try {
      out.push_back(
          {sorted_json::parse(values[o.sweep_name].dump()), sorted_json::parse(read_json_file(rf).dump()), rf});
    } catch (const std::exception& e) {
      throw NodeError("param 'report_node': cannot read the report of configuration " + dir.string() + ": " + e.what());
    }
  }
  if (out.size() < 2)
    throw NodeError("param 'sweep': '" + file.string() + "' has " + std::to_string(out.size()) +
                    " ok configurations; a spread needs at least 2");
  return out;
}

// "<key>_mean" / "<key>_std" for every number the reports hold under `obj`.
sorted_json summarise(const std::vector<const sorted_json*>& objs) {
  std::map<std::string, std::vector<double>> values;
  for (const sorted_json* o : objs)
    for (const auto& [k, v] : o->items())
      if (v.is_number()) values[k].push_back(v.get<double>());
  sorted_json out = sorted_json::object();
  for (const auto& [k, v] : values) {
    const Spread s = spread_of(v);
    out[k + "_mean"] = s.mean;
    out[k + "_std"] = s.std;
    out[k + "_n"] = s.n;
  }
  return out;
}

void run_seeds(NodeContext& ctx) {
  const SeedsOptions o = seeds_params().read(ctx.params());
  const fs::path file = ctx.path_param("sweep");
  if (file.empty()) throw NodeError("param 'sweep': give the sweep.json of an ibrflow sweep over seeds");
  const std::vector<SeedReport> reports = read_seed_reports(file, o);

  // One run's frame times only: every report's timing, pooled.
  std::vector<TimingSource> sources;
  for (const auto& r : reports)
    if (r.report.contains("timing") && r.report["timing"].contains("sources"))
      for (auto& s : timing_sources(json{{"timing_sources", json::parse(r.report["timing"]["sources"].dump())}}))
        sources.push_back(std::move(s));
  const TimingCheck timing = check_timing(sources);
  if (timing.mixed && !o.allow_mixed_timing)
    throw NodeError("the seeds' " + timing.message +
                    ". Run the sweep with --retime, or set allow_mixed_timing to keep them flagged");

  std::set<std::string> names;
  for (const auto& r : reports)
    if (r.report.contains("methods"))
      for (const auto& [m, v] : r.report["methods"].items()) names.insert(m);
  sorted_json methods = sorted_json::object(), seeds = sorted_json::array();
  for (const auto& r : reports) seeds.push_back(r.label);
  for (const auto& m : names) {
    std::vector<const sorted_json*> objs;
    for (const auto& r : reports)
      if (r.report["methods"].contains(m)) objs.push_back(&r.report["methods"][m]);
    methods[m] = summarise(objs);
  }
  std::vector<const sorted_json*> paired, speedup;
  for (const auto& r : reports) {
    if (r.report.contains("paired")) paired.push_back(&r.report["paired"]);
    if (r.report.contains("speedup")) speedup.push_back(&r.report["speedup"]);
  }
  sorted_json per_seed = sorted_json::array();
  for (const auto& r : reports) {
    sorted_json row = {{o.sweep_name, r.label}};
    if (r.report.contains("paired")) row["paired"] = r.report["paired"];
    for (const auto& m : names)
      if (r.report["methods"].contains(m) && r.report["methods"][m].contains("psnr"))
        row["psnr"][m] = r.report["methods"][m]["psnr"];
    per_seed.push_back(row);
  }
  sorted_json j = {{"ibrflow_seeds_report", 1},
                   {"sweep", file.string()},
                   {"sweep_name", o.sweep_name},
                   {"seeds", seeds},
                   {"methods", methods},
                   {"paired", summarise(paired)},
                   {"speedup", summarise(speedup)},
                   {"per_seed", per_seed},
                   {"timing", sorted_json::parse(timing.to_json().dump())},
                   {"tuning", o.tuning.empty() ? sorted_json(nullptr) : sorted_json(o.tuning)}};
  if (timing.mixed) j["timing"]["message"] = timing.message;
  std::string csv = "method,psnr_mean,psnr_std,frame_ms_median_mean,frame_ms_median_std,n\n";
  for (const auto& [m, v] : methods.items()) {
    const auto num = [&](const char* k) {
      return v.contains(k) ? format_number(v[k].get<double>(), 8) : std::string();
    };
    csv += m + "," + num("psnr_mean") + "," + num("psnr_std") + "," + num("frame_ms_median_mean") + "," +
           num("frame_ms_median_std") + "," + num("psnr_n") + "\n";
  }
  ArtifactWriter& out = ctx.output("report");
  out.write_text("report.json", j.dump(2) + "\n");
  out.write_text("report.csv", csv);
  out.meta() = {{"seeds", seeds}, {"methods", json(std::vector<std::string>(names.begin(), names.end()))}};
  ctx.log().info("{} seeds of {}: {} methods", reports.size(), file.string(), names.size());
}

}  // namespace

const ParamTable<SeedsOptions>& seeds_params() {
  using P = SeedsOptions;
  static const auto t =
      ParamTable<P>()
          .path("sweep", &P::sweep,
                "the sweep.json of an ibrflow sweep over seeds (every configuration's report is read; "
                "their contents are part of the cache key)")
          .references(sweep_reports)
          .text("sweep_name", &P::sweep_name, "the sweep whose values label the configurations (the seeds)")
          .text("report_node", &P::report_node, "the id of the ibr.eval.report node in the swept graph")
          .text("tuning", &P::tuning, "what the defaults were tuned on, repeated in the report")
          .flag("allow_mixed_timing", &P::allow_mixed_timing,
                "keep frame times of different runs (flagged) instead of failing");
  return t;
}

NodeType seeds_node() {
  return NodeTypeBuilder("ibr.eval.seeds", 1)
      .label("Multi-seed report")
      .category("eval")
      .doc(
          "The benchmark over several seeds as one report: reads an ibrflow sweep's sweep.json, the "
          "report.json of every ok configuration, and writes report.json with seeds (the sweep's values), "
          "methods.<NAME>.<value>_mean / _std / _n for every number of the per-seed reports (psnr_mean, "
          "psnr_std, frame_ms_median_mean, ...), paired (Selective minus the best single method: "
          "selective_minus_best_single_psnr_mean / _std), speedup (ratios' mean and std), per_seed, and "
          "timing (refused when the seeds' frame times come from different runs unless allow_mixed_timing); "
          "report.csv one row per method. Fewer than 2 ok configurations are refused: a spread needs two.")
      .output("report", DataType::Report, "report.json, report.csv")
      .params(seeds_params())
      .run(run_seeds)
      .build();
}

}  // namespace ibrflow::eval
