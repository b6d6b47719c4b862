// Encodings the self-contained HTML report needs: base64 data URIs for
// images and HTML escaping for names that come from the data.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <string_view>

namespace ibrflow::eval {

// RFC 4648 base64 with '=' padding.
std::string base64(std::string_view bytes);
// "data:image/png;base64,..." of an 8-bit image; std::runtime_error when
// OpenCV cannot encode it.
std::string png_data_uri(const cv::Mat& image);
// & < > " ' replaced by entities.
std::string html_escape(std::string_view s);
// Shortest of "%.{digits}g", for tables and CSV: deterministic across runs.
std::string format_number(double v, int digits = 6);

}  // namespace ibrflow::eval
