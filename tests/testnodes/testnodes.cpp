#include "testnodes.h"

#include "ibrflow/fsutil.h"
#include "ibrflow/plugin.h"

#include <chrono>
#include <thread>

namespace ibrflow::testnodes {
namespace {

double value_of(const Artifact& a) { return json::parse(read_file(a.file("value.json"))).at("value").get<double>(); }

void write_value(NodeContext& ctx, double v) { ctx.output("out").write_json("value.json", json{{"value", v}}); }

// The merge of test.items and test.items_plus: the chunks' sums added, their item files kept.
void merge_item_files(NodeContext& ctx, const std::vector<std::map<std::string, Artifact>>& chunks) {
  double sum = 0;
  for (const auto& c : chunks) {
    const Artifact& a = c.at("out");
    sum += value_of(a);
    for (const auto& [rel, info] : a.files())
      if (rel != "value.json") std::filesystem::copy_file(a.file(rel), ctx.output("out").path(rel));
  }
  write_value(ctx, sum);
}

}  // namespace

std::atomic<int>& run_count() {
  static std::atomic<int> n{0};
  return n;
}

std::atomic<int>& item_count() {
  static std::atomic<int> n{0};
  return n;
}

double read_value(const std::filesystem::path& dir) { return value_of(Artifact::open(dir)); }

void register_all(Registry& r) {
  r.add(NodeTypeBuilder("test.const", 1)
            .doc("Outputs a constant.")
            .output("out", DataType::Value, "the constant")
            .param_float("value", 0.0, std::nullopt, std::nullopt, "", "value to output")
            .param_int("verbosity", 0, 0, 3, "", "log detail (does not change results)")
            .no_invalidate()
            .run([](NodeContext& ctx) {
              ++run_count();
              write_value(ctx, ctx.param<double>("value"));
            })
            .build());
  r.add(NodeTypeBuilder("test.add", 2)
            .doc("a + b + bias.")
            .input("a", DataType::Value, "first term")
            .input("b", DataType::Value, "second term", false)
            .output("out", DataType::Value, "sum")
            .param_float("bias", 0.0, -1e6, 1e6, "", "added to the sum")
            .upgrade([](json& p, int from) {
              // Version 1 called the bias "offset".
              if (from < 2 && p.contains("offset")) {
                p["bias"] = p["offset"];
                p.erase("offset");
              }
            })
            .run([](NodeContext& ctx) {
              ++run_count();
              double s = value_of(ctx.input("a")) + ctx.param<double>("bias");
              if (ctx.has_input("b")) s += value_of(ctx.input("b"));
              ctx.progress(1.0, "added");
              write_value(ctx, s);
            })
            .build());
  r.add(NodeTypeBuilder("test.timed", 1)
            .doc("Copies a and records the device it ran on: a node whose outputs hold time figures.")
            .input("a", DataType::Value, "value")
            .output("out", DataType::Value, "copy")
            .param_bool("record_host", false, "also record the framework's own 'host' field (refused)")
            .param_float("scale", 1.0, -1e6, 1e6, "", "the copy is a x scale")
            .timed()
            .run([](NodeContext& ctx) {
              ++run_count();
              ctx.record("gl_renderer", "test GL");
              if (ctx.param<bool>("record_host")) ctx.record("host", "elsewhere");
              write_value(ctx, value_of(ctx.input("a")) * ctx.param<double>("scale"));
            })
            .build());
  r.add(NodeTypeBuilder("test.gpu", 1)
            .doc("Copies a; its cluster jobs ask for a GPU, as a renderer's do.")
            .category("render")
            .input("a", DataType::Value, "value")
            .output("out", DataType::Value, "copy")
            .resources({.cpus = 1, .memory_gb = 1, .gpus = 1, .minutes = 5})
            .run([](NodeContext& ctx) {
              ++run_count();
              write_value(ctx, value_of(ctx.input("a")));
            })
            .build());
  r.add(NodeTypeBuilder("test.sum", 1)
            .doc("Sum of every linked value, and the values in link order.")
            .multi_input("in", DataType::Value, "terms")
            .output("out", DataType::Value, "sum")
            .run([](NodeContext& ctx) {
              ++run_count();
              double s = 0;
              json order = json::array();
              for (const Artifact* a : ctx.inputs("in")) {
                s += value_of(*a);
                order.push_back(value_of(*a));
              }
              ctx.output("out").write_json("value.json", json{{"value", s}, {"order", order}});
            })
            .build());
  r.add(NodeTypeBuilder("test.fail", 1)
            .doc("Always throws.")
            .input("in", DataType::Value, "ignored", false)
            .output("out", DataType::Value, "never written")
            .param_string("message", "boom", "exception message")
            .run([](NodeContext& ctx) {
              ++run_count();
              ctx.output("out").write_text("partial.txt", "half");
              throw NodeError(ctx.param<std::string>("message"));
            })
            .build());
  const auto wait = [](NodeContext& ctx) {
    ++run_count();
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(ctx.param<double>("seconds"));
    ctx.output("out").write_text("partial.txt", "half");
    while (std::chrono::steady_clock::now() < end) {
      ctx.check_cancel();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    write_value(ctx, ctx.has_input("in") ? value_of(ctx.input("in")) : 0.0);
  };
  for (const bool alone : {false, true}) {
    NodeTypeBuilder b(alone ? "test.wait_alone" : "test.wait", 1);
    b.doc(alone ? "test.wait, run with no other node at once." : "Waits, checking for cancellation every millisecond.")
        .input("in", DataType::Value, "passed through", false)
        .output("out", DataType::Value, "the input value, or 0")
        .param_float("seconds", 0.05, 0, 3600, "s", "how long to wait")
        .run(wait);
    if (alone) b.exclusive();
    r.add(b.build());
  }
  // Parallel over n items: item i is i * i, one file per item; value.json
  // sums them. A chunk whose range holds fail_item throws while the file
  // fail_marker exists (so a test can fail a chunk, then let it pass).
  r.add(NodeTypeBuilder("test.items", 1)
            .doc("Squares of 0..n-1, chunked over the items.")
            .input("n", DataType::Value, "how many items")
            .output("out", DataType::Value, "sum of the squares; NNNN.item.json per item")
            .param_float("seconds", 0.0, 0, 3600, "s", "time per item")
            .param_int("fail_item", -1, -1, 1000000, "", "the item that fails while fail_marker exists")
            .param_path("fail_marker", "", "a file: while it exists, fail_item fails")
            .no_invalidate()
            .run([](NodeContext& ctx) {
              ++run_count();
              const int n = static_cast<int>(value_of(ctx.input("n")));
              const auto [b, e] = ctx.item_range(n);
              double sum = 0;
              for (int i = b; i < e; ++i) {
                ++item_count();
                if (i == ctx.param<long long>("fail_item") && !ctx.param<std::string>("fail_marker").empty() &&
                    std::filesystem::exists(ctx.path_param("fail_marker")))
                  throw NodeError("item " + std::to_string(i) + " fails");
                std::this_thread::sleep_for(std::chrono::duration<double>(ctx.param<double>("seconds")));
                char name[32];
                std::snprintf(name, sizeof name, "%04d.item.json", i);
                ctx.output("out").write_json(name, json{{"item", i}, {"square", i * i}});
                sum += i * i;
              }
              write_value(ctx, sum);
            })
            .chunked({.items = [](const InputMap& in,
                                  const json&) { return static_cast<int>(value_of(*in.at("n").front())); },
                      .block = 3,
                      .merge = merge_item_files,
                      .doc = "items"})
            .build());
  // Chunked over the items of the test.items linked to 'in', one for one
  // (Chunking::same_items_as): item i is that item's square plus one plus 'extra'.
  auto item_files = [](const Artifact& a) {
    int n = 0;
    for (const auto& [rel, info] : a.files())
      n += rel.size() > 10 && rel.compare(rel.size() - 10, 10, ".item.json") == 0;
    return n;
  };
  r.add(
      NodeTypeBuilder("test.items_plus", 1)
          .doc("Each item of a test.items plus one, chunked over the same items.")
          .input("in", DataType::Value, "a test.items output")
          .input("extra", DataType::Value, "added to each item", false)
          .output("out", DataType::Value, "sum of the items plus one each; NNNN.item.json per item")
          .no_invalidate()
          .run([item_files](NodeContext& ctx) {
            ++run_count();
            const Artifact& in = ctx.input("in");
            const auto [b, e] = ctx.item_range(item_files(in));
            const double extra = ctx.has_input("extra") ? value_of(ctx.input("extra")) : 0;
            double sum = 0;
            for (int i = b; i < e; ++i) {
              ++item_count();
              char name[32];
              std::snprintf(name, sizeof name, "%04d.item.json", i);
              const double v = json::parse(read_file(in.file(name))).at("square").get<double>() + 1 + extra;
              ctx.output("out").write_json(name, json{{"item", i}, {"square", v}});
              sum += v;
            }
            write_value(ctx, sum);
          })
          .chunked({.items = [item_files](const InputMap& in, const json&) { return item_files(*in.at("in").front()); },
                    .block = 3,
                    .merge = merge_item_files,
                    .doc = "items",
                    .same_items_as = "in"})
          .build());
  r.add(NodeTypeBuilder("test.file", 1)
            .doc("Size of an input file.")
            .output("out", DataType::Value, "size in bytes")
            .param_path("path", "", "file to measure")
            .run([](NodeContext& ctx) {
              ++run_count();
              write_value(ctx, static_cast<double>(std::filesystem::file_size(ctx.path_param("path"))));
            })
            .build());
}

}  // namespace ibrflow::testnodes
