// The closed set of data types that travel on ports, and their on-disk form.
//
// Every port value is a folder holding `manifest.json` plus standard files
// (PNG/EXR images, PLY points and meshes, .npy arrays, JSON), so that cached
// outputs can be opened with OpenCV, NumPy or MeshLab and moved between
// machines. The framework only knows the type ids and their documentation; the
// readers and writers of each form live with the nodes that use them.
#pragma once

#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace ibrflow {

enum class DataType {
  Scene,          // calibrated cameras + images + points (+ mesh)
  ImageSet,       // images of the same size/format, one per view
  DepthMaps,      // float32 depth per view (camera-space Z, 0 = none)
  PointCloud,     // points with colours/normals/visibility
  Mesh,           // triangle mesh with optional texture
  Superpixels,    // per-view int32 label map + adjacency + features
  Labels,         // per-view, per-superpixel labels with probabilities
  Detections,     // per-view 2D boxes with class and score
  ObjectPoses,    // per-object model id + 4x4 pose + scale
  Renders,        // rendered images with per-frame timings and cameras
  Metrics,        // named scalar / table values
  Report,         // human-readable report (HTML/JSON/CSV files)
  Value,          // one small JSON value (numbers, strings, objects)
  DepthSamples,   // per-view, per-superpixel depth samples (real MVS and synthesized)
  Planes,         // per-view, per-superpixel planes and fronto-parallel depths
  ModelDatabase,  // normalised 3D models with their renders and descriptors
  TrainedModel,   // a learned model file with its training record
  Features,       // dense per-pixel feature maps per view (descriptors, photo-consistency)
};

struct DataTypeInfo {
  DataType type;
  std::string_view id;         // stable id used in graph files and manifests
  std::string_view doc;        // one line
  std::string_view disk_form;  // what the folder holds, for users and tools
};

// All types, in declaration order.
std::span<const DataTypeInfo> all_data_types();
const DataTypeInfo& info(DataType t);
std::string_view to_string(DataType t);
std::optional<DataType> data_type_from_string(std::string_view id);

}  // namespace ibrflow
