// An out-of-tree ibrflow plugin with one node type, example.scale, that
// multiplies a number. It uses only the installed ibrflow headers and
// nlohmann::json, so it builds against any ibrflow install.
#include <ibrflow/fsutil.h>
#include <ibrflow/plugin.h>
#include <spdlog/spdlog.h>

#include <cmath>
#include <string>

namespace {

using namespace ibrflow;

// A Value artifact is a folder with value.json: {"value": <JSON>}.
double read_number(const Artifact& a) {
  const json j = json::parse(read_file(a.file("value.json")));
  if (!j.is_object() || !j.contains("value") || !j["value"].is_number())
    throw NodeError("artifact '" + a.dir().string() + "': value.json holds no number");
  return j["value"].get<double>();
}

void run_scale(NodeContext& ctx) {
  // An optional input: the linked value when there is one, else the param.
  const double x = ctx.has_input("in") ? read_number(ctx.input("in")) : ctx.param<double>("value");
  const double y = x * ctx.param<double>("factor");
  // JSON cannot hold infinity or NaN; say so instead of writing null.
  if (!std::isfinite(y)) throw NodeError("result " + std::to_string(y) + " is not finite");
  ctx.log().info("{} * {} = {}", x, ctx.param<double>("factor"), y);
  ctx.output("out").write_json("value.json", json{{"value", y}});
  ctx.progress(1.0, "scaled");
}

}  // namespace

// The plugin's name ("example") is what `ibrflow nodes` lists; the registry
// refuses a second plugin of the same name or a node type id already taken.
IBRFLOW_PLUGIN("example") {
  registry.add(NodeTypeBuilder("example.scale", 1)  // bump the version when results change
                   .label("Scale a number")
                   .category("example")
                   .doc("Multiplies a number by 'factor': the value linked to 'in', or the "
                        "'value' param when 'in' is not linked.")
                   .input("in", DataType::Value, "number to scale (optional)", /*required=*/false)
                   .output("out", DataType::Value, "factor times the number")
                   .param_float("value", 1.0, -1e12, 1e12, "", "number used when 'in' is unlinked")
                   .param_float("factor", 2.0, -1e6, 1e6, "", "multiplier")
                   .run(run_scale)
                   .build());
}
