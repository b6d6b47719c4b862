#include "ibrflow/data/metrics.h"

#include "ibrflow/fsutil.h"
#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

using namespace ibrflow;
using namespace ibrflow::data;
using ibrflow::test::TempDir;

namespace {
auto error_of(auto&& fn) { return ibrflow::test::error_of<DataError>(fn); }
}  // namespace

TEST(Metrics, RoundTripsValuesAndTablesInOrder) {
  TempDir tmp;
  Metrics m;
  m.set("psnr_db", 31.5);
  m.set("ssim", 0.9);
  m.set("psnr_db", 32.0);  // replaces, keeps position
  MetricsTable& t = m.table("per_image");
  t.columns = {"name", "psnr_db", "identical"};
  t.rows.push_back({"a", 30.0, false});
  t.rows.push_back({"b", 34.0, true});
  ArtifactWriter w(tmp / "m", DataType::Metrics);
  write_metrics(w, m);
  const Metrics r = read_metrics(w.finish());
  ASSERT_EQ(r.values.size(), 2u);
  EXPECT_EQ(r.values[0].first, "psnr_db");
  EXPECT_DOUBLE_EQ(*r.get("psnr_db"), 32.0);
  EXPECT_DOUBLE_EQ(*r.get("ssim"), 0.9);
  EXPECT_FALSE(r.get("lpips").has_value());
  const MetricsTable* rt = r.find_table("per_image");
  ASSERT_NE(rt, nullptr);
  EXPECT_EQ(rt->columns, t.columns);
  ASSERT_EQ(rt->rows.size(), 2u);
  EXPECT_EQ(rt->rows[1][0], "b");
  EXPECT_EQ(rt->rows[1][2], true);
  EXPECT_EQ(r.find_table("other"), nullptr);
}

TEST(Metrics, RefusesNonFiniteAndRaggedTables) {
  TempDir tmp;
  ArtifactWriter w(tmp / "m", DataType::Metrics);
  Metrics m;
  m.set("psnr_db", std::numeric_limits<double>::infinity());
  auto msg = error_of([&] { write_metrics(w, m); });
  EXPECT_NE(msg.find("metric 'psnr_db' is not finite"), std::string::npos) << msg;

  Metrics n;
  n.table("t").columns = {"a", "b"};
  n.table("t").rows.push_back({1.0});
  msg = error_of([&] { write_metrics(w, n); });
  EXPECT_NE(msg.find("1 cells for 2 columns"), std::string::npos) << msg;

  Metrics k;
  k.table("t").columns = {"a"};
  k.table("t").rows.push_back({std::nan("")});
  msg = error_of([&] { write_metrics(w, k); });
  EXPECT_NE(msg.find("not finite"), std::string::npos) << msg;

  ArtifactWriter v(tmp / "v", DataType::Value);
  msg = error_of([&] { write_metrics(v, Metrics{}); });
  EXPECT_NE(msg.find("not metrics"), std::string::npos) << msg;
}

TEST(Metrics, ReaderNamesBrokenFile) {
  TempDir tmp;
  ArtifactWriter w(tmp / "m", DataType::Metrics);
  w.write_json("metrics.json", json{{"values", {{"psnr", "high"}}}});
  const auto msg = error_of([&] { read_metrics(w.finish()); });
  EXPECT_NE(msg.find("metrics.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'psnr' is not a number"), std::string::npos) << msg;

  ArtifactWriter e(tmp / "e", DataType::Metrics);
  const auto msg2 = error_of([&] { read_metrics(e.finish()); });
  EXPECT_NE(msg2.find("missing file 'metrics.json'"), std::string::npos) << msg2;
}

TEST(Value, RoundTripsNumbersAndObjects) {
  TempDir tmp;
  ArtifactWriter w(tmp / "v", DataType::Value);
  write_value(w, 2.5);
  const Artifact a = w.finish();
  EXPECT_DOUBLE_EQ(read_number(a), 2.5);
  // The same form the framework's test nodes write.
  EXPECT_EQ(read_file(a.file("value.json")), "{\n  \"value\": 2.5\n}\n");

  ArtifactWriter o(tmp / "o", DataType::Value);
  write_value(o, json{{"label", "car"}, {"score", 0.75}});
  const Artifact b = o.finish();
  EXPECT_EQ(read_value(b)["label"], "car");
  const auto msg = error_of([&] { read_number(b); });
  EXPECT_NE(msg.find("not a number"), std::string::npos) << msg;
}

TEST(Value, RefusesNonFinite) {
  TempDir tmp;
  ArtifactWriter w(tmp / "v", DataType::Value);
  auto msg = error_of([&] { write_value(w, json{{"x", {1.0, std::nan("")}}}); });
  EXPECT_NE(msg.find("not finite"), std::string::npos) << msg;
  msg = error_of([&] { write_value(w, std::numeric_limits<double>::infinity()); });
  EXPECT_NE(msg.find("not finite"), std::string::npos) << msg;
}
