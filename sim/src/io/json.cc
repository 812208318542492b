// The JSON reader on nlohmann-json (Debian nlohmann-json3-dev): it parses, this file keeps the
// project's stricter rules (no duplicate keys, nesting <= 32, input <= 64 MiB, at most 4 Mi
// values) and turns the result into the small Value tree the callers walk. Errors carry
// nlohmann's byte position.
#include "xd/sim/json.h"

#include <set>
#include <string>

#include <nlohmann/json.hpp>

namespace xd::sim::json {
namespace {

constexpr int kMaxDepth = 32;
constexpr size_t kMaxInputBytes = 64u << 20;
// Values (numbers, strings, arrays, objects ...) in one document. 64 MiB of "0," is 32 Mi values,
// about 4 GB as two trees; 4 Mi stays near 0.5 GB and holds any file the tools write (a giant
// pack's graph is ~0.1 Mi values, a plot of 100 episodes of 1000 steps 0.2 Mi).
constexpr size_t kMaxValues = size_t{1} << 22;

using Json = nlohmann::ordered_json;  // members in file order

struct Rejected {
  std::string why;
};

void convert(const Json& in, Value* out) {
  switch (in.type()) {
    case Json::value_t::null: out->type = Type::kNull; break;
    case Json::value_t::boolean:
      out->type = Type::kBool;
      out->boolean = in.get<bool>();
      break;
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      out->type = Type::kNumber;
      out->number = in.get<double>();
      break;
    case Json::value_t::string:
      out->type = Type::kString;
      out->string = in.get<std::string>();
      break;
    case Json::value_t::array:
      out->type = Type::kArray;
      out->items.resize(in.size());
      for (size_t i = 0; i < in.size(); ++i) convert(in[i], &out->items[i]);
      break;
    case Json::value_t::object:
      out->type = Type::kObject;
      for (const auto& [key, value] : in.items()) {
        out->members.emplace_back(key, Value());
        convert(value, &out->members.back().second);
      }
      break;
    default: out->type = Type::kNull; break;  // binary / discarded: not produced by parse()
  }
}

}  // namespace

const Value* Value::find(const char* key) const {
  if (type != Type::kObject) return nullptr;
  for (const auto& m : members) {
    if (m.first == key) return &m.second;
  }
  return nullptr;
}

bool parse(const char* text, size_t size, Value* out, std::string* error) {
  *out = Value();
  auto fail = [error](const std::string& why) {
    if (error != nullptr) *error = why;
    return false;
  };
  if (text == nullptr && size > 0) return fail("null input");
  if (size > kMaxInputBytes) return fail("byte 0: input larger than 64 MiB");
  // The callback sees every key and nesting level as it is read: duplicate keys and deep
  // nesting are refused before the tree grows.
  std::vector<std::set<std::string>> keys;
  size_t values = 0;
  auto strict = [&keys, &values](int depth, nlohmann::json::parse_event_t event, Json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if (event == Event::value || event == Event::object_start || event == Event::array_start) {
      if (++values > kMaxValues) throw Rejected{"more than " + std::to_string(kMaxValues) + " values"};
    }
    if (event == Event::object_start || event == Event::array_start) {
      if (depth >= kMaxDepth) throw Rejected{"nesting deeper than 32"};
      if (event == Event::object_start) keys.emplace_back();
    } else if (event == Event::object_end) {
      keys.pop_back();
    } else if (event == Event::key) {
      if (!keys.back().insert(parsed.get<std::string>()).second) {
        throw Rejected{"duplicate key \"" + parsed.get<std::string>() + "\""};
      }
    }
    return true;
  };
  try {
    const Json root = Json::parse(text, text + size, strict, /*allow_exceptions=*/true, /*ignore_comments=*/false);
    convert(root, out);
  } catch (const Rejected& r) {
    return fail(r.why);
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte: the 1-based position nlohmann stopped at; what(): its description.
    std::string what = e.what();
    const size_t colon = what.find(": ");
    return fail("byte " + std::to_string(e.byte) + ": " + (colon == std::string::npos ? what : what.substr(colon + 2)));
  } catch (const nlohmann::json::exception& e) {  // e.g. out_of_range.406: "number overflow parsing '1e999'"
    const std::string what = e.what();
    const size_t bracket = what.find("] ");
    return fail(bracket == std::string::npos ? what : what.substr(bracket + 2));
  }
  return true;
}

}  // namespace xd::sim::json
