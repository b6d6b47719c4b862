#include "ibrflow/editor/preview_data.h"

#include "ibrflow/artifact.h"
#include "ibrflow/data/npy.h"
#include "ibrflow/fsutil.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ibrflow::editor {
namespace {

PreviewImage from_mat(const cv::Mat& m, const std::string& label) {
  cv::Mat img = m;
  if (img.depth() == CV_16U) img.convertTo(img, CV_8U, 1.0 / 257.0);
  cv::Mat rgba;
  switch (img.channels()) {
    case 1:
      cv::cvtColor(img, rgba, cv::COLOR_GRAY2RGBA);
      break;
    case 3:
      cv::cvtColor(img, rgba, cv::COLOR_BGR2RGBA);
      break;
    case 4:
      cv::cvtColor(img, rgba, cv::COLOR_BGRA2RGBA);
      break;
    default:
      throw std::runtime_error(label + ": " + std::to_string(img.channels()) + " channels");
  }
  PreviewImage p;
  p.label = label;
  p.width = rgba.cols;
  p.height = rgba.rows;
  p.rgba.assign(rgba.datastart, rgba.dataend);
  return p;
}

PreviewImage read_png(const fs::path& file, const std::string& label) {
  const cv::Mat m = cv::imread(file.string(), cv::IMREAD_UNCHANGED);
  if (m.empty()) throw std::runtime_error(file.string() + ": cannot be decoded as an image");
  return from_mat(m, label);
}

json read_json(const fs::path& f) { return json::parse(read_file(f)); }

// Files the manifest lists, sorted, that end with `suffix` (and start with `prefix`).
std::vector<std::string> listed(const Artifact& a, const std::string& suffix, const std::string& prefix = "") {
  std::vector<std::string> out;
  for (const auto& [rel, info] : a.files())
    if (rel.size() >= suffix.size() && rel.compare(rel.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        rel.rfind(prefix, 0) == 0)
      out.push_back(rel);
  std::sort(out.begin(), out.end());
  return out;
}

void image_set(const Artifact& a, PreviewData& p, std::size_t max) {
  const json j = read_json(a.file("images.json"));
  const json& files = j.at("files");
  for (std::size_t i = 0; i < files.size() && p.images.size() < max; ++i) {
    const std::string name =
        j.contains("names") && i < j["names"].size() ? j["names"][i].get<std::string>() : files[i].get<std::string>();
    p.images.push_back(read_png(a.file(files[i].get<std::string>()), name));
  }
}

// By camera name, as strokes over them are keyed; an older scene without
// names by file.
void scene_images(const Artifact& a, PreviewData& p, std::size_t max) {
  const json j = a.has_file("scene.json") ? read_json(a.file("scene.json")) : json::object();
  if (j.contains("cameras") && j["cameras"].is_array()) {
    for (const auto& c : j["cameras"])
      if (p.images.size() < max && c.contains("image") && a.has_file(c["image"].get<std::string>()))
        p.images.push_back(read_png(a.file(c["image"].get<std::string>()), c.value("name", std::string())));
    if (!p.images.empty()) return;
  }
  for (const auto& rel : listed(a, ".png", "images/"))
    if (p.images.size() < max) p.images.push_back(read_png(a.file(rel), rel));
}

void depth_files(const Artifact& a, PreviewData& p, std::size_t max) {
  for (const auto& rel : listed(a, ".depth.npy")) {
    if (p.images.size() >= max) break;
    const data::NpyArray z = data::read_npy(a.file(rel));
    if (z.dtype != "<f4" || z.shape.size() != 2)
      throw std::runtime_error(a.file(rel).string() + ": expected float32 [H, W], got " + z.dtype);
    p.images.push_back(colour_depth(z.as<float>(), static_cast<int>(z.shape[1]), static_cast<int>(z.shape[0]), rel));
  }
}

void superpixels(const Artifact& a, PreviewData& p, std::size_t max) {
  const json j = read_json(a.file("superpixels.json"));
  for (const auto& v : j.at("views")) {
    if (p.images.size() >= max) break;
    const std::string name = v.value("name", std::string());
    if (v.contains("boundaries") && a.has_file(v["boundaries"].get<std::string>())) {
      p.images.push_back(read_png(a.file(v["boundaries"].get<std::string>()), name));
      continue;
    }
    const data::NpyArray l = data::read_npy(a.file(v.at("labels").get<std::string>()));
    if (l.dtype != "<i4" || l.shape.size() != 2)
      throw std::runtime_error(a.dir().string() + ": labels of view '" + name + "' are not int32 [H, W]");
    p.images.push_back(
        colour_labels(l.as<std::int32_t>(), static_cast<int>(l.shape[1]), static_cast<int>(l.shape[0]), name));
  }
}

void labels(const Artifact& a, PreviewData& p, std::size_t max) {
  const json j = read_json(a.file("labels.json"));
  for (const auto& v : j.at("views"))
    if (p.images.size() < max && v.contains("image"))
      p.images.push_back(read_png(a.file(v["image"].get<std::string>()), v.value("name", std::string())));
  if (j.contains("proportions")) p.text += "proportions (%): " + j["proportions"].dump(2) + "\n";
}

void json_text(const Artifact& a, PreviewData& p) {
  for (const auto& rel : listed(a, ".json")) {
    if (a.files().at(rel).first > 64 * 1024) {
      p.text += rel + ": " + std::to_string(a.files().at(rel).first) + " bytes\n";
      continue;
    }
    p.text += rel + ":\n" + read_json(a.file(rel)).dump(2) + "\n";
  }
}

}  // namespace

PreviewImage colour_depth(const float* z, int width, int height, const std::string& label) {
  const std::size_t n = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::vector<float> valid;
  valid.reserve(n);
  for (std::size_t i = 0; i < n; ++i)
    if (std::isfinite(z[i]) && z[i] > 0) valid.push_back(z[i]);
  float lo = 0, hi = 1;
  if (!valid.empty()) {
    auto at = [&](double q) {
      auto it = valid.begin() + static_cast<std::ptrdiff_t>(q * static_cast<double>(valid.size() - 1));
      std::nth_element(valid.begin(), it, valid.end());
      return *it;
    };
    lo = at(0.02);
    hi = at(0.98);
  }
  const float span = hi > lo ? hi - lo : 1.0f;  // a flat map still shows as one colour
  cv::Mat grey(height, width, CV_8U), valid_mask(height, width, CV_8U);
  for (std::size_t i = 0; i < n; ++i) {
    const bool ok = std::isfinite(z[i]) && z[i] > 0;
    const float t = ok ? std::clamp((z[i] - lo) / span, 0.0f, 1.0f) : 0.0f;
    grey.data[i] = static_cast<std::uint8_t>(std::lround(255.0f * (1.0f - t)));  // near = warm
    valid_mask.data[i] = ok ? 255 : 0;
  }
  cv::Mat bgr;
  cv::applyColorMap(grey, bgr, cv::COLORMAP_TURBO);
  bgr.setTo(cv::Scalar(0, 0, 0), valid_mask == 0);
  char range[96];
  std::snprintf(range, sizeof range, " (%.3g .. %.3g)", static_cast<double>(lo), static_cast<double>(hi));
  return from_mat(bgr, label + range);
}

PreviewImage colour_labels(const std::int32_t* ids, int width, int height, const std::string& label) {
  cv::Mat bgr(height, width, CV_8UC3);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const std::int32_t id =
          ids[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)];
      const bool edge =
          (x + 1 < width &&
           ids[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x + 1)] !=
               id) ||
          (y + 1 < height &&
           ids[static_cast<std::size_t>(y + 1) * static_cast<std::size_t>(width) + static_cast<std::size_t>(x)] != id);
      // A multiplicative hash spreads neighbouring ids over distinct colours.
      const std::uint32_t h = static_cast<std::uint32_t>(id) * 2654435761u;
      bgr.at<cv::Vec3b>(y, x) = edge ? cv::Vec3b(255, 255, 255)
                                     : cv::Vec3b(static_cast<std::uint8_t>(64 + (h >> 24) % 192),
                                                 static_cast<std::uint8_t>(64 + (h >> 16) % 192),
                                                 static_cast<std::uint8_t>(64 + (h >> 8) % 192));
    }
  return from_mat(bgr, label);
}

PreviewData load_preview(const fs::path& dir, std::size_t max) {
  const Artifact a = Artifact::open(dir);
  PreviewData p;
  p.type = std::string(to_string(a.type()));
  switch (a.type()) {
    case DataType::ImageSet:
      image_set(a, p, max);
      break;
    case DataType::Renders:
      image_set(a, p, max);
      depth_files(a, p, max);
      if (a.has_file("renders.json"))
        p.text += "timing: " + read_json(a.file("renders.json")).value("timing", json()).dump(2) + "\n";
      break;
    case DataType::Scene:
      scene_images(a, p, max);
      break;
    case DataType::DepthMaps:
      depth_files(a, p, max);
      break;
    case DataType::Superpixels:
      superpixels(a, p, max);
      break;
    case DataType::Labels:
      labels(a, p, max);
      break;
    default:
      json_text(a, p);
      break;
  }
  if (!a.meta().empty()) p.text += "meta: " + a.meta().dump(2) + "\n";
  return p;
}

}  // namespace ibrflow::editor
