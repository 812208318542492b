// A strict JSON reader (RFC 8259, parsed by nlohmann-json; on top: no duplicate keys, nesting
// <= 32, input <= 64 MiB, at most 4 Mi values), for the problem file and plot inputs. Writers
// use nlohmann-json directly.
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

}  // namespace xd::sim::json
