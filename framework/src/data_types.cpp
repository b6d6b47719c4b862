#include "ibrflow/data_types.h"

#include <array>
#include <stdexcept>

namespace ibrflow {
namespace {

constexpr std::array kTypes{
    DataTypeInfo{DataType::Scene, "scene", "calibrated views, sparse points and optional mesh",
                 "scene.json (cameras: K, R, t, size, image file; normalisation transform), "
                 "images/NNNN.png, points.ply (+ visibility.npy), optional mesh.ply"},
    DataTypeInfo{DataType::ImageSet, "images", "one image per view, same size",
                 "images.json (names, size, colour space) + NNNN.png (8/16-bit) or NNNN.exr"},
    DataTypeInfo{DataType::DepthMaps, "depth_maps", "camera-space Z per pixel per view, 0 = none",
                 "depth.json + NNNN.npy (float32 HxW)"},
    DataTypeInfo{DataType::PointCloud, "points", "3D points with colour, normal and visibility",
                 "points.ply (binary little endian) + optional visibility.json"},
    DataTypeInfo{DataType::Mesh, "mesh", "triangle mesh, optionally textured",
                 "mesh.ply or mesh.obj (+ .mtl, textures)"},
    DataTypeInfo{DataType::Superpixels, "superpixels", "per-view superpixel segmentation",
                 "NNNN.labels.npy (int32 HxW) + NNNN.json (adjacency, centroids, colours)"},
    DataTypeInfo{DataType::Labels, "labels", "per-view, per-superpixel labels and probabilities",
                 "NNNN.json (label, probability per superpixel) + NNNN.png (colour view)"},
    DataTypeInfo{DataType::Detections, "detections", "per-view 2D object boxes",
                 "detections.json (per view: boxes [x0,y0,x1,y1] px, class, score, truncated; "
                 "optional multi-view objects)"},
    DataTypeInfo{DataType::ObjectPoses, "object_poses", "placed object models",
                 "poses.json (per object: ranked models, model id, 4x4 model-to-world similarity, scale, "
                 "residual)"},
    DataTypeInfo{DataType::Renders, "renders", "rendered frames with cameras and timings",
                 "renders.json (camera, frame_ms per frame) + NNNN.png"},
    DataTypeInfo{DataType::Metrics, "metrics", "named scalar values and tables", "metrics.json"},
    DataTypeInfo{DataType::Report, "report", "human-readable report",
                 "report.json, report.csv, report.html (+ images)"},
    DataTypeInfo{DataType::Value, "value", "one small JSON value", "value.json"},
    DataTypeInfo{DataType::DepthSamples, "depth_samples",
                 "per-view depth samples, each in a superpixel, real or synthesized",
                 "samples.json (views, columns) + NNNN.samples.npy (float64 [N, 6]: superpixel, x, "
                 "y, depth, weight, flags)"},
    DataTypeInfo{DataType::Planes, "planes", "per-view, per-superpixel plane and median depth",
                 "planes.json (views) + NNNN.planes.npy (float64 [K, 8]: nx, ny, nz, d, median "
                 "depth, inliers, stability, flags)"},
    DataTypeInfo{DataType::ModelDatabase, "model_database",
                 "normalised 3D models with renders from fixed viewpoints and descriptors",
                 "database.json (models: file, dimensions m, normalisation; viewpoints) + "
                 "MMM/mesh.ply, MMM/VVV.png (colour), MMM/VVV.mask.png, MMM/VVV.depth.npy, "
                 "descriptors.npy"},
    DataTypeInfo{DataType::TrainedModel, "trained_model", "a learned model and its training record",
                 "model.json (kind, training set, figures) + the model's own files"},
    DataTypeInfo{DataType::Features, "features", "dense per-pixel feature maps per view",
                 "features.json (kind, views: camera, size, channels, files) + NNNN.<name>.npy (float32 "
                 "[H, W, C])"},
};

}  // namespace

std::span<const DataTypeInfo> all_data_types() { return kTypes; }

const DataTypeInfo& info(DataType t) {
  for (const auto& i : kTypes)
    if (i.type == t) return i;
  throw std::logic_error("unknown DataType");
}

std::string_view to_string(DataType t) { return info(t).id; }

std::optional<DataType> data_type_from_string(std::string_view id) {
  for (const auto& i : kTypes)
    if (i.id == id) return i.type;
  return std::nullopt;
}

}  // namespace ibrflow
