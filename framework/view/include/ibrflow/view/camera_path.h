// Camera paths: keyframed cameras in time, sampled into the frames of a
// fly-through video (the way IBR results are shown, thesis ch. 3 videos).
//
// File form (JSON):
//   {"ibrflow_camera_path": 1,
//    "keyframes": [{"time": 0.0, "width": 512, "height": 384,
//                   "fx": .., "fy": .., "cx": .., "cy": ..,
//                   "R": [9 numbers, row-major], "t": [3 numbers]}, ...]}
// Cameras as ViewCamera (x_c = R X + t, pixel centres at integer + 0.5);
// times in seconds, finite, >= 0 and strictly increasing; R a rotation
// (re-orthonormalised when off by round-off, refused otherwise).
#pragma once

#include "ibrflow/params.h"  // json
#include "ibrflow/view.h"

#include <filesystem>
#include <string>
#include <vector>

namespace ibrflow::view {

struct CameraKeyframe {
  double time = 0;  // seconds
  ViewCamera camera;
};

struct CameraPath {
  std::vector<CameraKeyframe> keys;  // by increasing time
  double duration() const;           // last time - first time; 0 for 0 or 1 key
};

// Throws std::invalid_argument "<source>: keyframes[i].<field>: <problem>"
// for an empty path, times not finite, negative or not strictly increasing,
// a bad size or focal length, or an R that is no rotation (tolerance 2e-6).
void check_camera_path(const CameraPath& path, const std::string& source = "camera path");

// The camera at `time` (clamped to the keys' span): centres on a centripetal
// Catmull-Rom spline through every key, rotations by shortest-arc slerp
// between the neighbouring keys, intrinsics linear, size of the earlier key.
// Exactly the key's camera at a key's time. Throws std::invalid_argument for
// a bad path or a NaN time.
ViewCamera sample_path(const CameraPath& path, double time);

// Frame times first + i / fps up to the last key inclusive (at least one).
// Throws std::invalid_argument for fps <= 0 or not finite, or more than
// kMaxFrames frames.
inline constexpr long kMaxFrames = 1'000'000;
std::vector<double> frame_times(const CameraPath& path, double fps);
std::vector<ViewCamera> path_frames(const CameraPath& path, double fps);

json to_json(const CameraPath& path);
// Parses and checks the file form; errors name `source` and the field
// ("path.json: keyframes[2].R: needs 9 numbers").
CameraPath camera_path_from_json(const json& j, const std::string& source);
CameraPath read_camera_path(const std::filesystem::path& file);
// Atomically (temp file + rename).
void write_camera_path(const std::filesystem::path& file, const CameraPath& path);

}  // namespace ibrflow::view
