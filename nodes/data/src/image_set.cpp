#include "ibrflow/data/image_set.h"

#include "artifact_json.h"
#include "ibrflow/fsutil.h"

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <set>

namespace ibrflow::data {

using detail::describe;

std::string_view to_string(Encoding e) {
  switch (e) {
    case Encoding::Srgb8:
      return "srgb8";
    case Encoding::Linear16:
      return "linear16";
  }
  return "?";
}

std::optional<Encoding> encoding_from_string(std::string_view s) {
  if (s == "srgb8") return Encoding::Srgb8;
  if (s == "linear16") return Encoding::Linear16;
  return std::nullopt;
}

int ImageSetInfo::cv_type() const { return CV_MAKETYPE(encoding == Encoding::Srgb8 ? CV_8U : CV_16U, channels); }

namespace {

constexpr const char* kHeader = "images.json";

std::string size_text(int w, int h) { return std::to_string(w) + "x" + std::to_string(h); }

std::string index_name(std::size_t i) {
  char b[32];
  std::snprintf(b, sizeof b, "%04zu", i);
  return b;
}

std::string format_text(int depth, int channels) {
  return std::string(depth == CV_8U    ? "8-bit"
                     : depth == CV_16U ? "16-bit"
                                       : "non-PNG-depth") +
         " " + std::to_string(channels) + "-channel";
}

}  // namespace

// ---- writing ---------------------------------------------------------------

ImageSetWriter::ImageSetWriter(ArtifactWriter& out) : out_(out) {
  if (out.type() != DataType::ImageSet)
    throw DataError(describe(out.dir()) + " is a " + std::string(to_string(out.type())) + " output, not an image set");
}

std::string ImageSetWriter::where() const { return describe(out_.dir()); }

void ImageSetWriter::add(const cv::Mat& image, std::string name) {
  if (finished_) throw DataError(where() + ": image added after finish()");
  const std::size_t i = info_.files.size();
  if (name.empty()) name = index_name(i);
  const std::string what = where() + ": image " + std::to_string(i) + " ('" + name + "')";
  if (image.empty()) throw DataError(what + " is empty");
  if (image.dims != 2) throw DataError(what + " is not a 2-D image");
  if (image.depth() != CV_8U && image.depth() != CV_16U)
    throw DataError(what + " has a depth PNG cannot store: convert to CV_8U or CV_16U first");
  if (image.channels() != 1 && image.channels() != 3 && image.channels() != 4)
    throw DataError(what + " has " + std::to_string(image.channels()) + " channels; an image set holds 1, 3 or 4");
  if (i == 0) {
    info_.width = image.cols;
    info_.height = image.rows;
    info_.channels = image.channels();
    info_.encoding = image.depth() == CV_8U ? Encoding::Srgb8 : Encoding::Linear16;
  } else if (image.cols != info_.width || image.rows != info_.height) {
    throw DataError(what + " is " + size_text(image.cols, image.rows) + " but the set is " +
                    size_text(info_.width, info_.height) + ": size mismatch between images");
  } else if (image.type() != info_.cv_type()) {
    throw DataError(what + " is " + format_text(image.depth(), image.channels()) + " but the set is " +
                    format_text(info_.cv_type() & CV_MAT_DEPTH_MASK, info_.channels));
  }
  for (const auto& n : info_.names)
    if (n == name) throw DataError(what + ": duplicate name '" + name + "'");

  const std::string file = index_name(i) + ".png";
  // Fixed compression settings: the same pixels give the same bytes, which
  // keeps downstream cache keys and golden tests stable.
  const std::vector<int> opts{cv::IMWRITE_PNG_COMPRESSION, 3};
  bool ok = false;
  try {
    ok = cv::imwrite(out_.path(file).string(), image, opts);
  } catch (const cv::Exception& e) {
    throw DataError(where() + ": cannot write '" + file + "': " + e.what());
  }
  if (!ok) throw DataError(where() + ": cannot write '" + file + "'");
  info_.names.push_back(std::move(name));
  info_.files.push_back(file);
  ++info_.count;
}

const ImageSetInfo& ImageSetWriter::finish() {
  if (finished_) throw DataError(where() + ": finish() called twice");
  finished_ = true;
  json names = json::array(), files = json::array();
  for (const auto& n : info_.names) names.push_back(n);
  for (const auto& f : info_.files) files.push_back(f);
  out_.write_json(kHeader, json{{"count", info_.count},
                                {"width", info_.width},
                                {"height", info_.height},
                                {"channels", info_.channels},
                                {"encoding", std::string(to_string(info_.encoding))},
                                {"names", names},
                                {"files", files}});
  out_.meta()["count"] = info_.count;
  out_.meta()["width"] = info_.width;
  out_.meta()["height"] = info_.height;
  return info_;
}

void write_image_set(ArtifactWriter& out, const std::vector<cv::Mat>& images, const std::vector<std::string>& names) {
  if (!names.empty() && names.size() != images.size())
    throw DataError(describe(out.dir()) + ": " + std::to_string(images.size()) + " images but " +
                    std::to_string(names.size()) + " names");
  ImageSetWriter w(out);
  for (std::size_t i = 0; i < images.size(); ++i) w.add(images[i], names.empty() ? "" : names[i]);
  w.finish();
}

// ---- reading ---------------------------------------------------------------

namespace {

int int_field(const json& j, const char* key, int lo, int hi, const std::string& where) {
  if (!j.contains(key) || !j[key].is_number_integer())
    throw DataError(where + ": '" + key + "' missing or not an integer");
  const long long v = j[key].get<long long>();
  if (v < lo || v > hi)
    throw DataError(where + ": '" + key + "' = " + std::to_string(v) + " is out of range [" + std::to_string(lo) +
                    ", " + std::to_string(hi) + "]");
  return static_cast<int>(v);
}

std::vector<std::string> string_list(const json& j, const char* key, int count, const std::string& where) {
  if (!j.contains(key) || !j[key].is_array()) throw DataError(where + ": '" + key + "' missing or not an array");
  if (static_cast<long long>(j[key].size()) != count)
    throw DataError(where + ": count mismatch: 'count' is " + std::to_string(count) + " but '" + key + "' has " +
                    std::to_string(j[key].size()) + " entries");
  std::vector<std::string> out;
  for (const auto& v : j[key]) {
    if (!v.is_string()) throw DataError(where + ": '" + key + "' holds a non-string " + v.dump());
    out.push_back(v.get<std::string>());
  }
  return out;
}

}  // namespace

ImageSetReader::ImageSetReader(const Artifact& a) : a_(a) {
  detail::expect_type(a, DataType::ImageSet);
  const json j = detail::read_json(a, kHeader);
  const std::string where = describe(a.dir()) + ": file '" + kHeader + "'";
  if (!j.is_object()) throw DataError(where + " must hold an object");
  constexpr int kMaxSide = 1 << 20;
  info_.count = int_field(j, "count", 0, 1 << 24, where);
  info_.width = int_field(j, "width", 0, kMaxSide, where);
  info_.height = int_field(j, "height", 0, kMaxSide, where);
  info_.channels = int_field(j, "channels", 0, 4, where);
  const std::string enc = j.value("encoding", "");
  const auto e = encoding_from_string(enc);
  if (!e) throw DataError(where + ": unknown encoding '" + enc + "' (srgb8 or linear16)");
  info_.encoding = *e;
  info_.names = string_list(j, "names", info_.count, where);
  info_.files = string_list(j, "files", info_.count, where);
  if (info_.count > 0 && (info_.width < 1 || info_.height < 1 || info_.channels == 2 || info_.channels < 1))
    throw DataError(where + ": " + std::to_string(info_.count) + " images of " + size_text(info_.width, info_.height) +
                    " with " + std::to_string(info_.channels) + " channels is not a valid set");
  std::set<std::string> seen;
  for (const auto& n : info_.names)
    if (!seen.insert(n).second) throw DataError(where + ": duplicate name '" + n + "'");
}

cv::Mat ImageSetReader::load(std::size_t i) const {
  if (i >= size())
    throw DataError(describe(a_.dir()) + ": image " + std::to_string(i) + " requested, set has " +
                    std::to_string(size()));
  const std::string& rel = info_.files[i];
  const std::string where = describe(a_.dir()) + ": file '" + rel + "' (image '" + info_.names[i] + "')";
  if (!a_.has_file(rel)) throw DataError(where + ": missing file (not in the manifest)");
  const fs::path p = a_.dir() / rel;
  // Checked before imread, which would block on a FIFO and read a device
  // without end.
  if (const std::string problem = regular_file_problem(p); !problem.empty())
    throw DataError(where + (problem.rfind("does not exist", 0) == 0 ? ": missing file" : ": it " + problem));
  cv::Mat m;
  try {
    m = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& ex) {
    throw DataError(where + ": unreadable PNG: " + ex.what());
  }
  if (m.empty()) throw DataError(where + ": unreadable PNG");
  if (m.cols != info_.width || m.rows != info_.height)
    throw DataError(where + " is " + size_text(m.cols, m.rows) + " but images.json says " +
                    size_text(info_.width, info_.height) + ": size mismatch");
  if (m.type() != info_.cv_type())
    throw DataError(where + " is " + format_text(m.depth(), m.channels()) + " but images.json says " +
                    format_text(info_.cv_type() & CV_MAT_DEPTH_MASK, info_.channels) + " (" +
                    std::string(to_string(info_.encoding)) + ")");
  return m;
}

ImageSet read_image_set(const Artifact& a) {
  ImageSetReader r(a);
  ImageSet s;
  s.names = r.info().names;
  s.images.reserve(r.size());
  for (std::size_t i = 0; i < r.size(); ++i) s.images.push_back(r.load(i));
  return s;
}

ImageSetInfo read_image_set_info(const Artifact& a) { return ImageSetReader(a).info(); }

}  // namespace ibrflow::data
