// data::Camera <-> the framework's ViewCamera (ibrflow/view.h): the same
// pinhole convention, so the conversion is exact both ways; the name and
// image file stay behind.
#pragma once

#include "ibrflow/data/scene.h"
#include "ibrflow/view.h"

namespace ibrflow::data {

inline ViewCamera to_view_camera(const Camera& c) {
  ViewCamera v;
  v.width = c.width;
  v.height = c.height;
  v.fx = c.fx;
  v.fy = c.fy;
  v.cx = c.cx;
  v.cy = c.cy;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) v.R[static_cast<std::size_t>(r * 3 + k)] = c.R(r, k);
    v.t[static_cast<std::size_t>(r)] = c.t(r);
  }
  return v;
}

inline Camera from_view_camera(const ViewCamera& v) {
  Camera c;
  c.width = v.width;
  c.height = v.height;
  c.fx = v.fx;
  c.fy = v.fy;
  c.cx = v.cx;
  c.cy = v.cy;
  for (int r = 0; r < 3; ++r) {
    for (int k = 0; k < 3; ++k) c.R(r, k) = v.R[static_cast<std::size_t>(r * 3 + k)];
    c.t(r) = v.t[static_cast<std::size_t>(r)];
  }
  return c;
}

}  // namespace ibrflow::data
