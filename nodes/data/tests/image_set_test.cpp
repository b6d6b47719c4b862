#include "ibrflow/data/image_set.h"

#include "ibrflow/hash.h"
#include "ibrflow_test/error_of.h"
#include "ibrflow_test/temp_dir.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <fstream>

using namespace ibrflow;
using namespace ibrflow::data;
using ibrflow::test::TempDir;

namespace {

auto error_of(auto&& fn) { return ibrflow::test::error_of<DataError>(fn); }

cv::Mat ramp(int w, int h, int type, int offset = 0) {
  cv::Mat m(h, w, type);
  const int ch = m.channels();
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < ch; ++c) {
        const int v = (x * 7 + y * 13 + c * 50 + offset);
        if (m.depth() == CV_8U)
          m.ptr<std::uint8_t>(y)[x * ch + c] = static_cast<std::uint8_t>(v % 256);
        else
          m.ptr<std::uint16_t>(y)[x * ch + c] = static_cast<std::uint16_t>((v * 257) % 65536);
      }
  return m;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0;
}

// An image set written by hand, so a test can break one part of it.
Artifact hand_made(const fs::path& dir, json header, const std::vector<cv::Mat>& pngs) {
  ArtifactWriter w(dir, DataType::ImageSet);
  for (std::size_t i = 0; i < pngs.size(); ++i) {
    char name[32];
    std::snprintf(name, sizeof name, "%04zu.png", i);
    cv::imwrite(w.path(name).string(), pngs[i]);
  }
  w.write_json("images.json", header);
  return w.finish();
}

json header(int count, int w, int h, int ch, const std::string& enc = "srgb8") {
  json names = json::array(), files = json::array();
  for (int i = 0; i < count; ++i) {
    char f[32];
    std::snprintf(f, sizeof f, "%04d.png", i);
    names.push_back("v" + std::to_string(i));
    files.push_back(f);
  }
  return {{"count", count},  {"width", w},     {"height", h},   {"channels", ch},
          {"encoding", enc}, {"names", names}, {"files", files}};
}

}  // namespace

TEST(ImageSet, RoundTrips8BitColour) {
  TempDir tmp;
  ArtifactWriter w(tmp / "a", DataType::ImageSet);
  const std::vector<cv::Mat> in{ramp(20, 10, CV_8UC3), ramp(20, 10, CV_8UC3, 5)};
  write_image_set(w, in, {"left", "right"});
  const Artifact a = w.finish();
  EXPECT_FALSE(a.verify().has_value());
  const ImageSet s = read_image_set(a);
  ASSERT_EQ(s.images.size(), 2u);
  EXPECT_TRUE(same(s.images[0], in[0]));
  EXPECT_TRUE(same(s.images[1], in[1]));
  EXPECT_EQ(s.names, (std::vector<std::string>{"left", "right"}));
  const ImageSetInfo info = read_image_set_info(a);
  EXPECT_EQ(info.width, 20);
  EXPECT_EQ(info.height, 10);
  EXPECT_EQ(info.channels, 3);
  EXPECT_EQ(info.encoding, Encoding::Srgb8);
  EXPECT_EQ(info.files, (std::vector<std::string>{"0000.png", "0001.png"}));
  EXPECT_EQ(a.meta().at("count").get<int>(), 2);
}

TEST(ImageSet, RoundTrips16BitAndAlphaAndDefaultNames) {
  TempDir tmp;
  for (int type : {CV_16UC1, CV_16UC3, CV_8UC4, CV_8UC1}) {
    ArtifactWriter w(tmp / ("t" + std::to_string(type)), DataType::ImageSet);
    write_image_set(w, {ramp(9, 7, type), ramp(9, 7, type, 3), ramp(9, 7, type, 9)});
    const ImageSet s = read_image_set(w.finish());
    ASSERT_EQ(s.images.size(), 3u);
    EXPECT_TRUE(same(s.images[2], ramp(9, 7, type, 9))) << "type " << type;
    EXPECT_EQ(s.names, (std::vector<std::string>{"0000", "0001", "0002"}));
  }
  ArtifactWriter w(tmp / "lin", DataType::ImageSet);
  write_image_set(w, {ramp(4, 4, CV_16UC3)});
  EXPECT_EQ(read_image_set_info(w.finish()).encoding, Encoding::Linear16);
}

TEST(ImageSet, EmptySetRoundTrips) {
  TempDir tmp;
  ArtifactWriter w(tmp / "e", DataType::ImageSet);
  write_image_set(w, {});
  const ImageSet s = read_image_set(w.finish());
  EXPECT_TRUE(s.images.empty());
}

TEST(ImageSet, SamePixelsGiveSameBytes) {
  TempDir tmp;
  std::string hashes[2];
  for (int k = 0; k < 2; ++k) {
    ArtifactWriter w(tmp / ("r" + std::to_string(k)), DataType::ImageSet);
    write_image_set(w, {ramp(33, 17, CV_8UC3)});
    hashes[k] = sha256_file(w.finish().file("0000.png"));
  }
  EXPECT_EQ(hashes[0], hashes[1]);
}

TEST(ImageSet, WriterRefusesMismatchedImages) {
  TempDir tmp;
  ArtifactWriter w(tmp / "a", DataType::ImageSet);
  ImageSetWriter iw(w);
  iw.add(ramp(8, 8, CV_8UC3), "first");
  auto msg = error_of([&] { iw.add(ramp(9, 8, CV_8UC3), "second"); });
  EXPECT_NE(msg.find("size mismatch"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'second'"), std::string::npos) << msg;
  EXPECT_NE(msg.find((tmp / "a").string()), std::string::npos) << msg;
  msg = error_of([&] { iw.add(ramp(8, 8, CV_16UC3)); });
  EXPECT_NE(msg.find("16-bit"), std::string::npos) << msg;
  msg = error_of([&] { iw.add(cv::Mat(8, 8, CV_32FC3, cv::Scalar::all(0.5))); });
  EXPECT_NE(msg.find("depth"), std::string::npos) << msg;
  msg = error_of([&] { iw.add(cv::Mat(8, 8, CV_8UC2, cv::Scalar::all(1))); });
  EXPECT_NE(msg.find("2 channels"), std::string::npos) << msg;
  msg = error_of([&] { iw.add(ramp(8, 8, CV_8UC3), "first"); });
  EXPECT_NE(msg.find("duplicate name"), std::string::npos) << msg;
  msg = error_of([&] { iw.add(cv::Mat()); });
  EXPECT_NE(msg.find("empty"), std::string::npos) << msg;
  iw.finish();
  EXPECT_EQ(read_image_set_info(w.finish()).count, 1);
}

TEST(ImageSet, WriterRefusesWrongNamesAndType) {
  TempDir tmp;
  ArtifactWriter w(tmp / "a", DataType::ImageSet);
  auto msg = error_of([&] { write_image_set(w, {ramp(4, 4, CV_8UC1)}, {"a", "b"}); });
  EXPECT_NE(msg.find("1 images but 2 names"), std::string::npos) << msg;
  ArtifactWriter v(tmp / "v", DataType::Value);
  msg = error_of([&] { ImageSetWriter iw(v); });
  EXPECT_NE(msg.find("not an image set"), std::string::npos) << msg;
}

TEST(ImageSet, ReaderNamesMissingFile) {
  TempDir tmp;
  // images.json lists two files, only one exists.
  const Artifact a = hand_made(tmp / "a", header(2, 8, 8, 3), {ramp(8, 8, CV_8UC3)});
  ImageSetReader r(a);
  EXPECT_TRUE(same(r.load(0), ramp(8, 8, CV_8UC3)));
  const auto msg = error_of([&] { r.load(1); });
  EXPECT_NE(msg.find("missing file"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0001.png"), std::string::npos) << msg;
  EXPECT_NE(msg.find((tmp / "a").string()), std::string::npos) << msg;

  // Listed in the manifest, then deleted.
  const Artifact b = hand_made(tmp / "b", header(1, 8, 8, 3), {ramp(8, 8, CV_8UC3)});
  fs::remove(tmp / "b" / "0000.png");
  const auto msg2 = error_of([&] { read_image_set(b); });
  EXPECT_NE(msg2.find("missing file"), std::string::npos) << msg2;
}

TEST(ImageSet, ReaderNamesSizeMismatch) {
  TempDir tmp;
  const Artifact a = hand_made(tmp / "a", header(2, 8, 8, 3), {ramp(8, 8, CV_8UC3), ramp(12, 8, CV_8UC3)});
  const auto msg = error_of([&] { read_image_set(a); });
  EXPECT_NE(msg.find("size mismatch"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0001.png"), std::string::npos) << msg;
  EXPECT_NE(msg.find("12x8"), std::string::npos) << msg;
  // Channels or depth that disagree with images.json.
  const Artifact b = hand_made(tmp / "b", header(1, 8, 8, 3, "linear16"), {ramp(8, 8, CV_8UC3)});
  const auto msg2 = error_of([&] { read_image_set(b); });
  EXPECT_NE(msg2.find("linear16"), std::string::npos) << msg2;
}

TEST(ImageSet, ReaderNamesCountMismatch) {
  TempDir tmp;
  json h = header(2, 8, 8, 3);
  h["count"] = 3;
  const Artifact a = hand_made(tmp / "a", h, {ramp(8, 8, CV_8UC3), ramp(8, 8, CV_8UC3)});
  const auto msg = error_of([&] { ImageSetReader r(a); });
  EXPECT_NE(msg.find("count mismatch"), std::string::npos) << msg;
  EXPECT_NE(msg.find("images.json"), std::string::npos) << msg;
}

TEST(ImageSet, ReaderNamesUnreadablePng) {
  TempDir tmp;
  ArtifactWriter w(tmp / "a", DataType::ImageSet);
  w.write_text("0000.png", "this is not a PNG");
  w.write_json("images.json", header(1, 8, 8, 3));
  const Artifact a = w.finish();
  const auto msg = error_of([&] { read_image_set(a); });
  EXPECT_NE(msg.find("unreadable PNG"), std::string::npos) << msg;
  EXPECT_NE(msg.find("0000.png"), std::string::npos) << msg;
}

TEST(ImageSet, ReaderRejectsBrokenHeaders) {
  TempDir tmp;
  {
    ArtifactWriter w(tmp / "nohdr", DataType::ImageSet);
    const auto msg = error_of([&] { read_image_set(w.finish()); });
    EXPECT_NE(msg.find("missing file 'images.json'"), std::string::npos) << msg;
  }
  {
    ArtifactWriter w(tmp / "badjson", DataType::ImageSet);
    w.write_text("images.json", "{\"count\": ");
    const auto msg = error_of([&] { read_image_set(w.finish()); });
    EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;
  }
  {
    json h = header(1, 8, 8, 3);
    h["encoding"] = "float32";
    const auto msg = error_of([&] { read_image_set(hand_made(tmp / "enc", h, {})); });
    EXPECT_NE(msg.find("unknown encoding 'float32'"), std::string::npos) << msg;
  }
  {
    json h = header(1, 8, 8, 3);
    h["width"] = -4;
    const auto msg = error_of([&] { read_image_set(hand_made(tmp / "neg", h, {})); });
    EXPECT_NE(msg.find("'width'"), std::string::npos) << msg;
  }
  {
    ArtifactWriter w(tmp / "val", DataType::Value);
    w.write_json("value.json", json{{"value", 1}});
    const auto msg = error_of([&] { read_image_set(w.finish()); });
    EXPECT_NE(msg.find("holds value, not images"), std::string::npos) << msg;
  }
}
