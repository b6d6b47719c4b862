#include "ibrflow/detect_dnn/dnn.h"

#include <algorithm>
#include <fstream>
#include <stdexcept>

namespace ibrflow::detect_dnn {
namespace fs = std::filesystem;

namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

// What to link instead, for the kinds ibrflow itself writes.
std::string kind_hint(const std::string& kind) {
  if (kind == "hog-svm-components")
    return ": that is ibr.detect.train's HOG detector, which ibr.detect.cars runs; link a model of kind 'dnn' "
           "or leave 'model' unlinked and set the 'weights' (and 'config') params";
  return ": link a model of kind 'dnn' or leave 'model' unlinked and set the 'weights' (and 'config') params";
}

// A file model.json names, which the artifact must hold.
fs::path listed_file(const Artifact& a, const json& j, const std::string& key, const std::string& where) {
  const std::string name = j.at(key).get<std::string>();
  if (name.empty() || !a.has_file(name))
    throw data::DataError(where + ": model.json '" + key + "' names '" + name + "', which the artifact does not hold");
  return a.file(name);
}

int input_size(const json& j, const std::string& key, const std::string& where) {
  const int v = j.value(key, 0);
  if (v < 0 || v > 8192) throw data::DataError(where + ": model.json '" + key + "' is " + std::to_string(v));
  return v;
}

}  // namespace

NetworkFiles read_dnn_model(const Artifact& a) {
  const std::string where = "model '" + a.dir().string() + "'";
  if (a.type() != DataType::TrainedModel) throw data::DataError(where + ": not a trained_model artifact");
  if (!a.has_file("model.json")) throw data::DataError(where + ": missing model.json");
  try {
    const json j = json::parse(std::ifstream(a.file("model.json")));
    const std::string kind = j.value("kind", std::string());
    if (kind != "dnn")
      throw data::DataError(where + ": model.json kind is '" + kind + "', not 'dnn' (a pretrained network)" +
                            kind_hint(kind));
    NetworkFiles f;
    f.weights = listed_file(a, j, "weights", where);
    if (j.contains("config")) f.config = listed_file(a, j, "config", where);
    if (j.contains("classes")) f.classes = listed_file(a, j, "classes", where);
    f.weights_param = where + " weights";
    f.config_param = where + " config";
    f.classes_param = where + " classes";
    f.input_width = input_size(j, "input_width", where);
    f.input_height = input_size(j, "input_height", where);
    return f;
  } catch (const json::exception& e) {
    throw data::DataError(where + ": malformed model.json: " + e.what());
  }
}

void write_dnn_model(ArtifactWriter& out, const NetworkFiles& f) {
  json j = {{"kind", "dnn"}};
  auto copy = [&](const fs::path& from, const std::string& key) {
    if (from.empty()) return;
    const std::string name = from.filename().string();
    fs::copy_file(from, out.path(name), fs::copy_options::overwrite_existing);
    j[key] = name;
  };
  copy(f.weights, "weights");
  copy(f.config, "config");
  copy(f.classes, "classes");
  if (f.input_width > 0) j["input_width"] = f.input_width;
  if (f.input_height > 0) j["input_height"] = f.input_height;
  out.write_json("model.json", j);
}

std::vector<std::string> read_class_names(const fs::path& file, const std::string& param) {
  std::ifstream in(file);
  if (!in) throw std::invalid_argument(param + ": cannot read the class names file " + file.string());
  std::vector<std::string> names;
  for (std::string line; std::getline(in, line);) names.push_back(trim(line));
  while (!names.empty() && names.back().empty()) names.pop_back();
  if (names.empty()) throw std::invalid_argument(param + ": the class names file " + file.string() + " is empty");
  for (std::size_t k = 0; k < names.size(); ++k)
    if (names[k].empty()) names[k] = "class_" + std::to_string(k);
  return names;
}

std::vector<std::string> split_names(const std::string& list) {
  std::vector<std::string> out;
  std::size_t from = 0;
  while (from <= list.size()) {
    const auto to = std::min(list.find(';', from), list.size());
    if (std::string n = trim(list.substr(from, to - from)); !n.empty()) out.push_back(std::move(n));
    from = to + 1;
  }
  return out;
}

}  // namespace ibrflow::detect_dnn
