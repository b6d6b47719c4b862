// The preview panel: an output's images (decoded in the background) shown as
// a GL texture with a view slider, and its JSON summary.
#pragma once

#include "ibrflow/editor/preview_data.h"

#include <filesystem>
#include <future>
#include <string>

namespace ibrflow::editor {

class Preview {
 public:
  Preview() = default;
  ~Preview();
  Preview(const Preview&) = delete;
  Preview& operator=(const Preview&) = delete;

  void show(const std::filesystem::path& artifact_dir, std::string title);
  void clear();
  bool empty() const { return title_.empty(); }
  const std::string& title() const { return title_; }
  // True once the data is decoded (or failed).
  bool ready() const { return !loading_.valid(); }
  void draw();

 private:
  void upload();

  std::string title_, error_;
  std::future<PreviewData> loading_;
  PreviewData data_;
  int index_ = 0, uploaded_ = -1;
  unsigned texture_ = 0;
};

}  // namespace ibrflow::editor
