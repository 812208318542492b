// A strict JSON reader (RFC 8259, parsed by nlohmann-json; on top: no duplicate keys, nesting
// <= 32, input <= 64 MiB) and a few writing helpers, for the problem file and plot inputs.
// Host-only (builds a small tree on the heap). Never throws; bad input gives false and a
// message with the byte offset.
#pragma once
#include <stddef.h>

#include <string>
#include <utility>
#include <vector>

namespace xd::sim::json {

enum class Type { kNull, kBool, kNumber, kString, kArray, kObject };

struct Value {
  Type type = Type::kNull;
  bool boolean = false;
  double number = 0.0;
  std::string string;
  std::vector<Value> items;                             // kArray
  std::vector<std::pair<std::string, Value>> members;   // kObject, in file order

  // The member named key, or null when absent (or when this is not an object).
  const Value* find(const char* key) const;
};

// Parses the whole text (only whitespace may follow the value). On failure returns false
// and sets *error to e.g. "byte 17: expected ',' or ']'".
bool parse(const char* text, size_t size, Value* out, std::string* error);

// A JSON string literal for s (quotes and escapes added).
std::string quote(const std::string& s);
// A number with enough digits to round-trip a float ("%.9g"); non-finite numbers are not
// JSON, so they become null.
std::string number(double v);

}  // namespace xd::sim::json
