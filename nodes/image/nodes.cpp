#include "ibrflow/image/nodes.h"

#include "ibrflow/data/image_set.h"
#include "ibrflow/data/metrics.h"
#include "ibrflow/image/budget.h"
#include "ibrflow/image/filters.h"
#include "ibrflow/image/pattern.h"
#include "ibrflow/image/quality.h"
#include "ibrflow/param_table.h"

#include <functional>
#include <string>

namespace ibrflow {
namespace {

using namespace ibrflow::image;

std::string describe_set(const std::string& port, const data::ImageSetInfo& i) {
  return "input '" + port + "' (" + std::to_string(i.count) + " images of " + std::to_string(i.width) + "x" +
         std::to_string(i.height) + ", " + std::to_string(i.channels) + " channels, " +
         std::string(data::to_string(i.encoding)) + ")";
}

void report(NodeContext& ctx, std::size_t done, std::size_t total, const std::string& what) {
  ctx.progress(total == 0 ? 1.0 : static_cast<double>(done) / static_cast<double>(total), what);
}

// Streams the "images" input through `fn` into the "images" output, one image
// at a time, so memory stays at one image whatever the set size.
void map_images(NodeContext& ctx, const std::string& verb, const std::function<cv::Mat(const cv::Mat&)>& fn) {
  const data::ImageSetReader in(ctx.input("images"));
  data::ImageSetWriter out(ctx.output("images"));
  for (std::size_t i = 0; i < in.size(); ++i) {
    ctx.check_cancel();
    out.add(fn(in.load(i)), in.name(i));
    report(ctx, i + 1, in.size(), verb + " " + in.name(i));
  }
  out.finish();
}

}  // namespace

// Params named once: each bound to its options struct's field.
const ParamTable<image::PatternSpec>& image::pattern_params() {
  using P = PatternSpec;
  static const auto t =
      ParamTable<P>()
          .number("count", &P::count, 1, 256, "images", "number of views along the street")
          .number("width", &P::width, 8, 8192, "px", "image width")
          .number("height", &P::height, 8, 8192, "px", "image height; the field of view is fixed by it")
          .number("seed", &P::seed, 0, 4294967295.0, "", "random seed of the street layout and textures")
          .number("overlap", &P::overlap, 0.0, 0.95, "fraction",
                  "share of a view's facade width seen again in the next view");
  return t;
}

const ParamTable<image::BlurOptions>& image::blur_params() {
  static const auto t = ParamTable<BlurOptions>().number("sigma", &BlurOptions::sigma, 0.0, 100.0, "px",
                                                         "standard deviation of the Gaussian");
  return t;
}

const ParamTable<image::ResizeOptions>& image::resize_params() {
  using P = ResizeOptions;
  static const auto t = ParamTable<P>()
                            .choice("mode", &P::mode, {{"scale", ResizeMode::Scale}, {"width", ResizeMode::Width}},
                                    "scale: multiply both sides by 'scale'; width: make images 'width' px wide")
                            .number("scale", &P::scale, 0.01, 16.0, "factor", "size factor (mode = scale)")
                            .enabled_if("mode", {"scale"})
                            .number("width", &P::width, 1, 16384, "px", "target width (mode = width)")
                            .enabled_if("mode", {"width"});
  return t;
}

namespace {

NodeType pattern_node() {
  return NodeTypeBuilder("ibr.image.pattern", 1)
      .label("Street test pattern")
      .category("image")
      .doc(
          "Procedural test scene with no input files: a textured street (facades with window "
          "grids, noise texture, ground gradient, lamp posts, distant skyline) seen from a "
          "camera sliding sideways, so consecutive images overlap like a photo sequence. "
          "The same params give byte-identical PNGs on every machine.")
      .output("images", DataType::ImageSet, "the views, 8-bit sRGB, 3 channels, left to right")
      .params(pattern_params())
      .run([](NodeContext& ctx) {
        const PatternSpec s = pattern_params().read(ctx.params());
        const StreetScene scene(s);  // refuses sets over the pixel budget
        ArtifactWriter& w = ctx.output("images");
        data::ImageSetWriter out(w);
        json cams = json::array();
        for (int i = 0; i < s.count; ++i) {
          ctx.check_cancel();
          out.add(scene.render(i));
          cams.push_back(scene.camera_x(i));
          report(ctx, static_cast<std::size_t>(i) + 1, static_cast<std::size_t>(s.count),
                 "rendered view " + std::to_string(i));
        }
        out.finish();
        // Camera positions along the street (facade depth 1), for nodes that
        // want ground truth.
        w.meta()["camera_x"] = cams;
      })
      .build();
}

NodeType blur_node() {
  return NodeTypeBuilder("ibr.image.blur", 1)
      .label("Gaussian blur")
      .category("image")
      .doc(
          "Gaussian blur of every image (mirrored borders, kernel size from sigma); "
          "sigma 0 copies the images unchanged.")
      .input("images", DataType::ImageSet, "images to blur (8- or 16-bit)")
      .output("images", DataType::ImageSet, "blurred images, same size, format and names")
      .params(blur_params())
      .run([](NodeContext& ctx) {
        const BlurOptions o = blur_params().read(ctx.params());
        map_images(ctx, "blurred", [&](const cv::Mat& m) { return gaussian_blur(m, o.sigma); });
      })
      .build();
}

NodeType resize_node() {
  return NodeTypeBuilder("ibr.image.resize", 1)
      .label("Resize")
      .category("image")
      .doc(
          "Resizes every image by a scale factor or to a target width (aspect ratio kept); "
          "area averaging when shrinking, bilinear when enlarging.")
      .input("images", DataType::ImageSet, "images to resize")
      .output("images", DataType::ImageSet, "resized images, same format and names")
      .params(resize_params())
      .run([](NodeContext& ctx) {
        const ResizeOptions o = resize_params().read(ctx.params());
        const data::ImageSetInfo info = data::read_image_set_info(ctx.input("images"));
        if (info.count == 0) {
          map_images(ctx, "resized", [](const cv::Mat& m) { return m; });
          return;
        }
        const cv::Size out = resized_size({info.width, info.height}, o.mode, o.scale, o.width);
        check_pixel_budget(info.count, out, "resizing " + describe_set("images", info), "lower 'scale' or 'width'");
        map_images(ctx, "resized", [&](const cv::Mat& m) { return resize_image(m, out); });
      })
      .build();
}

NodeType image_metrics_node() {
  return NodeTypeBuilder("ibr.eval.image_metrics", 1)
      .label("Image metrics")
      .category("eval")
      .doc(
          "PSNR (dB, peak 255 or 65535) and SSIM (11x11 Gaussian, sigma 1.5, mean of channels) "
          "of each image against the reference at the same index, and their means over "
          "images. Identical images get PSNR = 100 dB, flagged in 'psnr_capped'.")
      .input("images", DataType::ImageSet, "images to evaluate, e.g. renders")
      .input("reference", DataType::ImageSet, "ground truth: same count, size and format")
      .output("metrics", DataType::Metrics,
              "values psnr_db, ssim, mse (means), psnr_db_min, ssim_min, count, capped_count; "
              "table per_image")
      .run([](NodeContext& ctx) {
        const data::ImageSetReader a(ctx.input("images"));
        const data::ImageSetReader b(ctx.input("reference"));
        const auto& ia = a.info();
        const auto& ib = b.info();
        std::string differ;
        if (ia.count != ib.count)
          differ = "image count";
        else if (ia.width != ib.width || ia.height != ib.height)
          differ = "image size";
        else if (ia.channels != ib.channels)
          differ = "channel count";
        else if (ia.encoding != ib.encoding)
          differ = "encoding";
        if (!differ.empty())
          throw NodeError(describe_set("images", ia) + " and " + describe_set("reference", ib) + " differ in " +
                          differ + "; they must match image for image");
        SetQuality q;
        for (std::size_t i = 0; i < a.size(); ++i) {
          ctx.check_cancel();
          const cv::Mat x = a.load(i), ref = b.load(i);
          q.add({a.name(i), b.name(i), psnr(x, ref), ssim(x, ref)});
          report(ctx, i + 1, a.size(), "compared " + a.name(i));
        }
        data::write_metrics(ctx.output("metrics"), q.to_metrics());
      })
      .build();
}

}  // namespace

void register_image_nodes(Registry& registry) {
  registry.add(pattern_node());
  registry.add(blur_node());
  registry.add(resize_node());
  registry.add(image_metrics_node());
}

}  // namespace ibrflow
