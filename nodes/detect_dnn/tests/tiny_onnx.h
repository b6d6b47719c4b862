// An ONNX YOLO detector written byte by byte (protobuf wire format,
// only the fields OpenCV reads), so the ONNX path runs end to end without a
// downloaded model. Same answer as tiny_darknet.h's grid:
//
//   images [1, 3, 32, 32] -> Conv 1x1 (3 -> 6) -> MaxPool 8/8 -> Reshape
//   [1, 6, 16] -> Sigmoid -> Add(grid) -> output [1, 4 + 2, 16]
//
// The box attributes come out of the conv as 0, so Sigmoid gives 0.5 and the
// grid adds the rest: cx = 8 i + 4, cy = 8 j + 4 input px, w = 12, h = 4.
// The class scores are sigmoid(20 (R - B) - 10) (car) and sigmoid(20 (B - R)
// - 10) (person), without objectness: attributes first, as YOLOv8 exports.
// With `yolov5` the same answer comes as YOLOv5/v7 rows (see below).
#pragma once

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace ibrflow::test {

namespace onnx_wire {

inline void varint(std::string& out, std::uint64_t v) {
  while (v >= 0x80) {
    out += static_cast<char>((v & 0x7f) | 0x80);
    v >>= 7;
  }
  out += static_cast<char>(v);
}
inline void key(std::string& out, int field, int wire) { varint(out, static_cast<std::uint64_t>(field << 3 | wire)); }
inline void int_field(std::string& out, int field, std::int64_t v) {
  key(out, field, 0);
  varint(out, static_cast<std::uint64_t>(v));
}
inline void bytes_field(std::string& out, int field, const std::string& bytes) {
  key(out, field, 2);
  varint(out, bytes.size());
  out += bytes;
}

inline std::string ints_attribute(const std::string& name, const std::vector<std::int64_t>& v) {
  std::string a;
  bytes_field(a, 1, name);
  for (auto x : v) int_field(a, 8, x);  // ints
  int_field(a, 20, 7);                  // type INTS
  return a;
}
inline std::string node(const std::vector<std::string>& in, const std::string& out, const std::string& op,
                        const std::vector<std::string>& attributes = {}) {
  std::string n;
  for (const auto& i : in) bytes_field(n, 1, i);
  bytes_field(n, 2, out);
  bytes_field(n, 3, out + "_node");
  bytes_field(n, 4, op);
  for (const auto& a : attributes) bytes_field(n, 5, a);
  return n;
}
// float (1) or int64 (7) data as raw little-endian bytes.
template <class T>
std::string tensor(const std::string& name, const std::vector<std::int64_t>& dims, const std::vector<T>& data,
                   int data_type) {
  std::string t;
  for (auto d : dims) int_field(t, 1, d);
  int_field(t, 2, data_type);
  bytes_field(t, 8, name);
  bytes_field(t, 9, std::string(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(T)));
  return t;
}
inline std::string value_info(const std::string& name, const std::vector<std::int64_t>& dims) {
  std::string shape, tensor_type, type, v;
  for (auto d : dims) {
    std::string dim;
    int_field(dim, 1, d);
    bytes_field(shape, 1, dim);
  }
  int_field(tensor_type, 1, 1);  // float
  bytes_field(tensor_type, 2, shape);
  bytes_field(type, 1, tensor_type);
  bytes_field(v, 1, name);
  bytes_field(v, 2, type);
  return v;
}

}  // namespace onnx_wire

// yolov5: an objectness attribute (sigmoid(20 (R + B) - 40 G - 10)) before
// the classes and a final Transpose to [1, 16, 5 + 2], as YOLOv5/v7 export.
inline void write_tiny_onnx(const std::filesystem::path& file, bool yolov5 = false) {
  using namespace onnx_wire;
  const std::int64_t k = yolov5 ? 7 : 6;
  // Conv weights [k][3] on R, G, B; biases.
  std::vector<float> w(12, 0.0f), b = {0, 0, 0, 0};
  if (yolov5) w.insert(w.end(), {20, -40, 20}), b.push_back(-10);
  w.insert(w.end(), {20, 0, -20, -20, 0, 20});
  b.insert(b.end(), {-10, -10});
  std::vector<float> grid(static_cast<std::size_t>(k) * 16, 0.0f);
  for (int cell = 0; cell < 16; ++cell) {
    const int i = cell % 4, j = cell / 4;
    grid[static_cast<std::size_t>(0 * 16 + cell)] = 8.0f * i + 4 - 0.5f;
    grid[static_cast<std::size_t>(1 * 16 + cell)] = 8.0f * j + 4 - 0.5f;
    grid[static_cast<std::size_t>(2 * 16 + cell)] = 12 - 0.5f;
    grid[static_cast<std::size_t>(3 * 16 + cell)] = 4 - 0.5f;
  }
  std::string g;
  bytes_field(g, 1, node({"images", "W", "B"}, "conv", "Conv", {ints_attribute("kernel_shape", {1, 1})}));
  bytes_field(
      g, 1,
      node({"conv"}, "pool", "MaxPool", {ints_attribute("kernel_shape", {8, 8}), ints_attribute("strides", {8, 8})}));
  bytes_field(g, 1, node({"pool", "shape"}, "flat", "Reshape"));
  bytes_field(g, 1, node({"flat"}, "prob", "Sigmoid"));
  bytes_field(g, 1, node({"prob", "grid"}, yolov5 ? "boxes" : "output0", "Add"));
  if (yolov5) bytes_field(g, 1, node({"boxes"}, "output0", "Transpose", {ints_attribute("perm", {0, 2, 1})}));
  bytes_field(g, 2, "tiny_yolo");
  bytes_field(g, 5, tensor<float>("W", {k, 3, 1, 1}, w, 1));
  bytes_field(g, 5, tensor<float>("B", {k}, b, 1));
  bytes_field(g, 5, tensor<std::int64_t>("shape", {3}, {1, k, 16}, 7));
  bytes_field(g, 5, tensor<float>("grid", {1, k, 16}, grid, 1));
  bytes_field(g, 11, value_info("images", {1, 3, 32, 32}));
  bytes_field(
      g, 12, value_info("output0", yolov5 ? std::vector<std::int64_t>{1, 16, k} : std::vector<std::int64_t>{1, k, 16}));
  std::string opset, model;
  int_field(opset, 2, 12);
  int_field(model, 1, 7);  // ir_version
  bytes_field(model, 7, g);
  bytes_field(model, 8, opset);
  std::ofstream(file, std::ios::binary) << model;
}

}  // namespace ibrflow::test
