#include "xd/sim/ros_map.h"

#include <yaml.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <vector>

#include "xd/host/file_reader.h"
#include "xd/sim/map_image.h"

namespace xd::sim {
namespace {

Status fail(std::string* error, Status status, const std::string& why) {
  if (error != nullptr) *error = why;
  return status;
}

// Owns a libyaml parser and document for one parse (the C API needs explicit deletes).
class YamlDocument {
 public:
  YamlDocument() {
    std::memset(&parser_, 0, sizeof(parser_));
    std::memset(&doc_, 0, sizeof(doc_));
  }
  ~YamlDocument() {
    if (loaded_) yaml_document_delete(&doc_);
    if (parser_ready_) yaml_parser_delete(&parser_);
  }
  YamlDocument(const YamlDocument&) = delete;
  YamlDocument& operator=(const YamlDocument&) = delete;

  // "" or libyaml's problem with its line.
  std::string load(const char* text, size_t size) {
    if (yaml_parser_initialize(&parser_) == 0) return "libyaml could not start";
    parser_ready_ = true;
    yaml_parser_set_input_string(&parser_, reinterpret_cast<const unsigned char*>(text), size);
    if (yaml_parser_load(&parser_, &doc_) == 0) {
      return std::string("not valid YAML: ") +
             (parser_.problem != nullptr ? parser_.problem : "parse error") + " at line " +
             std::to_string(parser_.problem_mark.line + 1);
    }
    loaded_ = true;
    return "";
  }
  yaml_node_t* root() { return yaml_document_get_root_node(&doc_); }
  yaml_node_t* node(int index) { return yaml_document_get_node(&doc_, index); }

 private:
  yaml_parser_t parser_;
  yaml_document_t doc_;
  bool parser_ready_ = false;
  bool loaded_ = false;
};

bool scalar_text(const yaml_node_t* n, std::string* out) {
  if (n == nullptr || n->type != YAML_SCALAR_NODE) return false;
  out->assign(reinterpret_cast<const char*>(n->data.scalar.value), n->data.scalar.length);
  return true;
}

// A whole scalar as a finite double (YAML's own .inf/.nan spellings are not numbers here).
bool scalar_number(const yaml_node_t* n, double* out) {
  std::string s;
  if (!scalar_text(n, &s) || s.empty() || s.size() > 64 || s.find('\0') != std::string::npos) return false;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || !std::isfinite(v)) return false;
  // strtod also reads hex floats and "inf"/"nan": only decimal numbers are map numbers.
  for (char c : s) {
    if (!(c == '+' || c == '-' || c == '.' || c == 'e' || c == 'E' || (c >= '0' && c <= '9'))) return false;
  }
  *out = v;
  return true;
}

}  // namespace

Status parse_ros_map_yaml(const char* text, size_t size, RosMapYaml* out, std::string* error) {
  if (out == nullptr || (text == nullptr && size > 0)) return Status::kInvalidArgument;
  YamlDocument doc;
  const std::string why = doc.load(text, size);
  if (!why.empty()) return fail(error, Status::kCorrupt, why);
  yaml_node_t* root = doc.root();
  if (root == nullptr) return fail(error, Status::kCorrupt, "the YAML document is empty");
  if (root->type != YAML_MAPPING_NODE)
    return fail(error, Status::kCorrupt, "the top level must be a mapping of keys");
  RosMapYaml result;
  bool have_image = false, have_resolution = false, have_origin = false;
  std::vector<std::string> seen;
  for (yaml_node_pair_t* pair = root->data.mapping.pairs.start; pair < root->data.mapping.pairs.top; ++pair) {
    std::string key;
    if (!scalar_text(doc.node(pair->key), &key))
      return fail(error, Status::kCorrupt, "a key is not a plain name");
    for (const std::string& k : seen) {
      if (k == key) return fail(error, Status::kCorrupt, key + ": given twice");
    }
    seen.push_back(key);
    yaml_node_t* value = doc.node(pair->value);
    if (key == "image") {
      if (!scalar_text(value, &result.image) || result.image.empty() ||
          result.image.find('\0') != std::string::npos) {
        return fail(error, Status::kCorrupt, "image: expected a file name");
      }
      have_image = true;
    } else if (key == "resolution") {
      if (!scalar_number(value, &result.resolution_m) || !(result.resolution_m > 0.0)) {
        return fail(error, Status::kCorrupt, "resolution: expected a finite number > 0 (metres per cell)");
      }
      have_resolution = true;
    } else if (key == "origin") {
      if (value == nullptr || value->type != YAML_SEQUENCE_NODE ||
          value->data.sequence.items.top - value->data.sequence.items.start != 3) {
        return fail(error, Status::kCorrupt, "origin: expected [x, y, yaw]");
      }
      for (int k = 0; k < 3; ++k) {
        if (!scalar_number(doc.node(value->data.sequence.items.start[k]), &result.origin[k])) {
          return fail(error, Status::kCorrupt, "origin: expected [x, y, yaw] with three finite numbers");
        }
      }
      have_origin = true;
    } else if (key == "negate") {
      std::string s;
      if (!scalar_text(value, &s)) return fail(error, Status::kCorrupt, "negate: expected 0 or 1");
      if (s == "0" || s == "false" || s == "False") {
        result.thresholds.negate = false;
      } else if (s == "1" || s == "true" || s == "True") {
        result.thresholds.negate = true;
      } else {
        return fail(error, Status::kCorrupt, "negate: expected 0 or 1, not \"" + s + "\"");
      }
    } else if (key == "occupied_thresh" || key == "free_thresh") {
      double v = 0.0;
      if (!scalar_number(value, &v))
        return fail(error, Status::kCorrupt, key + ": expected a number from 0 to 1");
      (key == "free_thresh" ? result.thresholds.free : result.thresholds.occupied) = v;
    } else if (key == "mode") {
      if (!scalar_text(value, &result.mode))
        return fail(error, Status::kCorrupt, "mode: expected trinary or scale");
      if (result.mode == "raw") {
        return fail(error, Status::kUnsupported,
                    "mode: raw maps hold occupancy values, not greys: not supported");
      }
      if (result.mode != "trinary" && result.mode != "scale") {
        return fail(error, Status::kCorrupt, "mode: \"" + result.mode + "\" is not trinary, scale or raw");
      }
    } else {
      return fail(error, Status::kCorrupt, "unknown key \"" + key + "\"");
    }
  }
  if (!have_image) return fail(error, Status::kCorrupt, "image: missing");
  if (!have_resolution) return fail(error, Status::kCorrupt, "resolution: missing");
  if (!have_origin) return fail(error, Status::kCorrupt, "origin: missing");
  if (std::fabs(result.origin[2]) > 1e-9) {
    return fail(error, Status::kUnsupported,
                "origin: a yaw of " + std::to_string(result.origin[2]) +
                    " rad is not supported (rotate the image so that the map is axis-aligned, yaw 0)");
  }
  const std::string bad = threshold_error(result.thresholds);
  if (!bad.empty()) return fail(error, Status::kCorrupt, bad);
  *out = std::move(result);
  return Status::kOk;
}

Status ros_map_from_image(const RosMapYaml& yaml, const GrayImage& image, OccupancyMap* out,
                          std::string* error) {
  if (out == nullptr) return Status::kInvalidArgument;
  const std::string bad =
      map_geometry_error(image.width, image.height, yaml.resolution_m, yaml.origin[0], yaml.origin[1]);
  if (!bad.empty()) return fail(error, Status::kInvalidArgument, bad);
  OccupancyMap map;
  XD_RETURN_IF_ERROR(classify_image(image, yaml.thresholds, &map, error));
  map.resolution_m = yaml.resolution_m;
  map.origin_m = {static_cast<float>(yaml.origin[0]), static_cast<float>(yaml.origin[1])};
  *out = std::move(map);
  return Status::kOk;
}

Status read_ros_map(const std::string& yaml_path, OccupancyMap* out, std::string* error) {
  std::vector<uint8_t> text;
  std::string why = host::read_whole_file(yaml_path, kMaxMapYamlBytes, &text);
  if (!why.empty()) return fail(error, Status::kIoError, why);
  RosMapYaml yaml;
  Status s = parse_ros_map_yaml(reinterpret_cast<const char*>(text.data()), text.size(), &yaml, &why);
  if (s != Status::kOk) return fail(error, s, yaml_path + ": " + why);
  std::filesystem::path image_path(yaml.image);
  if (image_path.is_relative()) image_path = std::filesystem::path(yaml_path).parent_path() / image_path;
  std::vector<uint8_t> bytes;
  why = host::read_whole_file(image_path.string(), kMaxMapImageBytes, &bytes);
  if (!why.empty()) return fail(error, Status::kIoError, yaml_path + ": image: " + why);
  GrayImage image;
  s = decode_map_image(bytes.data(), bytes.size(), &image, &why);
  if (s != Status::kOk) return fail(error, s, image_path.string() + ": " + why);
  s = ros_map_from_image(yaml, image, out, &why);
  if (s != Status::kOk) return fail(error, s, yaml_path + ": " + why);
  return Status::kOk;
}

}  // namespace xd::sim
