// Colours of the canvas: one per port type (so a pin says what it carries),
// one per node category, one per run state.
#pragma once

#include "ibrflow/data_types.h"
#include "ibrflow/editor/run_controller.h"

#include <imgui.h>

#include <functional>
#include <string>

namespace ibrflow::editor::theme {

inline constexpr ImU32 kCanvasBg = IM_COL32(30, 32, 36, 255);
inline constexpr ImU32 kGrid = IM_COL32(48, 50, 56, 255);
inline constexpr ImU32 kNodeBg = IM_COL32(52, 55, 62, 245);
inline constexpr ImU32 kBorder = IM_COL32(80, 84, 94, 255);
inline constexpr ImU32 kHover = IM_COL32(150, 150, 160, 255);
inline constexpr ImU32 kSelected = IM_COL32(255, 196, 60, 255);
inline constexpr ImU32 kTitleText = IM_COL32(250, 250, 250, 255);
inline constexpr ImU32 kPortText = IM_COL32(205, 208, 215, 255);
inline constexpr ImU32 kGood = IM_COL32(90, 220, 110, 255);
inline constexpr ImU32 kBad = IM_COL32(235, 70, 60, 255);
inline constexpr ImU32 kDragLink = IM_COL32(220, 220, 220, 200);
inline constexpr ImU32 kBoxFill = IM_COL32(255, 196, 60, 40);
inline constexpr ImU32 kProgress = IM_COL32(60, 110, 190, 255);

// Hand-picked so that types linked side by side are told apart at a glance.
inline ImU32 type_colour(DataType t) {
  static constexpr ImU32 kColours[] = {
      IM_COL32(235, 80, 70, 255),    // scene
      IM_COL32(90, 200, 250, 255),   // images
      IM_COL32(150, 110, 245, 255),  // depth_maps
      IM_COL32(240, 240, 240, 255),  // points
      IM_COL32(170, 170, 120, 255),  // mesh
      IM_COL32(250, 175, 60, 255),   // superpixels
      IM_COL32(240, 110, 200, 255),  // labels
      IM_COL32(120, 230, 200, 255),  // detections
      IM_COL32(200, 140, 90, 255),   // object_poses
      IM_COL32(60, 140, 255, 255),   // renders
      IM_COL32(160, 235, 90, 255),   // metrics
      IM_COL32(130, 130, 140, 255),  // report
      IM_COL32(250, 235, 100, 255),  // value
      IM_COL32(40, 200, 120, 255),   // depth_samples
      IM_COL32(190, 90, 255, 255),   // planes
      IM_COL32(150, 180, 120, 255),  // model_database
      IM_COL32(230, 150, 160, 255),  // trained_model
      IM_COL32(100, 170, 170, 255),  // features
  };
  const auto i = static_cast<std::size_t>(t);
  return i < sizeof kColours / sizeof kColours[0] ? kColours[i] : IM_COL32(255, 255, 255, 255);
}

// Dark, desaturated: the white title text must stay readable on it.
inline ImU32 category_colour(const std::string& category) {
  const float h = static_cast<float>(std::hash<std::string>{}(category) % 360) / 360.0f;
  float r, g, b;
  ImGui::ColorConvertHSVtoRGB(h, 0.45f, 0.42f, r, g, b);
  return ImGui::ColorConvertFloat4ToU32(ImVec4(r, g, b, 1));
}

inline ImU32 state_colour(ViewState s) {
  switch (s) {
    case ViewState::Stale:
      return IM_COL32(150, 150, 150, 255);
    case ViewState::Cached:
      return IM_COL32(120, 170, 255, 255);
    case ViewState::Running:
      return IM_COL32(255, 220, 120, 255);
    case ViewState::Done:
      return IM_COL32(110, 220, 120, 255);
    case ViewState::Failed:
      return IM_COL32(255, 100, 90, 255);
    case ViewState::Skipped:
    case ViewState::Cancelled:
      return IM_COL32(220, 160, 90, 255);
  }
  return IM_COL32(255, 255, 255, 255);
}

}  // namespace ibrflow::editor::theme
