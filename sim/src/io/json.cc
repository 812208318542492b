#include "xd/sim/json.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace xd::sim::json {
namespace {

constexpr int kMaxDepth = 32;
constexpr size_t kMaxInputBytes = 64u << 20;

class Parser {
 public:
  Parser(const char* text, size_t size) : text_(text), size_(size) {}

  bool run(Value* out, std::string* error) {
    bool ok = size_ <= kMaxInputBytes ? value(out, 0) : fail("input larger than 64 MiB");
    if (ok) {
      skip_space();
      if (pos_ != size_) ok = fail("unexpected text after the JSON value");
    }
    if (!ok && error != nullptr) {
      char buf[48];
      std::snprintf(buf, sizeof(buf), "byte %zu: ", pos_);
      *error = buf + message_;
    }
    return ok;
  }

 private:
  bool fail(const char* message) {
    if (message_.empty()) message_ = message;
    return false;
  }
  void skip_space() {
    while (pos_ < size_ && (text_[pos_] == ' ' || text_[pos_] == '\t' || text_[pos_] == '\n' || text_[pos_] == '\r')) {
      ++pos_;
    }
  }
  bool literal(const char* word) {
    const size_t n = std::strlen(word);
    if (size_ - pos_ < n || std::memcmp(text_ + pos_, word, n) != 0) return fail("invalid literal");
    pos_ += n;
    return true;
  }

  bool value(Value* out, int depth) {
    if (depth > kMaxDepth) return fail("nesting deeper than 32");
    skip_space();
    if (pos_ >= size_) return fail("unexpected end of input");
    const char c = text_[pos_];
    if (c == '{') return object(out, depth);
    if (c == '[') return array(out, depth);
    if (c == '"') {
      out->type = Type::kString;
      return string(&out->string);
    }
    if (c == 't') {
      out->type = Type::kBool;
      out->boolean = true;
      return literal("true");
    }
    if (c == 'f') {
      out->type = Type::kBool;
      out->boolean = false;
      return literal("false");
    }
    if (c == 'n') {
      out->type = Type::kNull;
      return literal("null");
    }
    return number(out);
  }

  bool object(Value* out, int depth) {
    out->type = Type::kObject;
    ++pos_;  // '{'
    skip_space();
    if (pos_ < size_ && text_[pos_] == '}') {
      ++pos_;
      return true;
    }
    while (true) {
      skip_space();
      if (pos_ >= size_ || text_[pos_] != '"') return fail("expected a string key");
      std::string key;
      if (!string(&key)) return false;
      if (out->find(key.c_str()) != nullptr) return fail("duplicate key");
      skip_space();
      if (pos_ >= size_ || text_[pos_] != ':') return fail("expected ':'");
      ++pos_;
      out->members.emplace_back(std::move(key), Value());
      if (!value(&out->members.back().second, depth + 1)) return false;
      skip_space();
      if (pos_ < size_ && text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < size_ && text_[pos_] == '}') {
        ++pos_;
        return true;
      }
      return fail("expected ',' or '}'");
    }
  }

  bool array(Value* out, int depth) {
    out->type = Type::kArray;
    ++pos_;  // '['
    skip_space();
    if (pos_ < size_ && text_[pos_] == ']') {
      ++pos_;
      return true;
    }
    while (true) {
      out->items.emplace_back();
      if (!value(&out->items.back(), depth + 1)) return false;
      skip_space();
      if (pos_ < size_ && text_[pos_] == ',') {
        ++pos_;
        continue;
      }
      if (pos_ < size_ && text_[pos_] == ']') {
        ++pos_;
        return true;
      }
      return fail("expected ',' or ']'");
    }
  }

  bool string(std::string* out) {
    ++pos_;  // opening quote
    while (pos_ < size_) {
      const unsigned char c = static_cast<unsigned char>(text_[pos_++]);
      if (c == '"') return true;
      if (c < 0x20) return fail("control character in a string");
      if (c != '\\') {
        out->push_back(static_cast<char>(c));
        continue;
      }
      if (pos_ >= size_) break;
      const char e = text_[pos_++];
      switch (e) {
        case '"': out->push_back('"'); break;
        case '\\': out->push_back('\\'); break;
        case '/': out->push_back('/'); break;
        case 'b': out->push_back('\b'); break;
        case 'f': out->push_back('\f'); break;
        case 'n': out->push_back('\n'); break;
        case 'r': out->push_back('\r'); break;
        case 't': out->push_back('\t'); break;
        case 'u': {
          if (size_ - pos_ < 4) return fail("short \\u escape");
          unsigned code = 0;
          for (int k = 0; k < 4; ++k) {
            const char h = text_[pos_++];
            code <<= 4;
            if (h >= '0' && h <= '9') code |= static_cast<unsigned>(h - '0');
            else if (h >= 'a' && h <= 'f') code |= static_cast<unsigned>(h - 'a' + 10);
            else if (h >= 'A' && h <= 'F') code |= static_cast<unsigned>(h - 'A' + 10);
            else return fail("bad hex digit in \\u escape");
          }
          // Names and labels here are ASCII; keep other code points as '?' rather than
          // decoding surrogates.
          out->push_back(code < 0x80 ? static_cast<char>(code) : '?');
          break;
        }
        default: return fail("unknown escape in a string");
      }
    }
    return fail("unterminated string");
  }

  bool number(Value* out) {
    const size_t start = pos_;
    if (pos_ < size_ && text_[pos_] == '-') ++pos_;
    if (pos_ >= size_ || !(text_[pos_] >= '0' && text_[pos_] <= '9')) return fail("expected a value");
    if (text_[pos_] == '0') {
      ++pos_;
    } else {
      while (pos_ < size_ && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
    }
    if (pos_ < size_ && text_[pos_] == '.') {
      ++pos_;
      if (pos_ >= size_ || !(text_[pos_] >= '0' && text_[pos_] <= '9')) return fail("digit expected after '.'");
      while (pos_ < size_ && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
    }
    if (pos_ < size_ && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      ++pos_;
      if (pos_ < size_ && (text_[pos_] == '+' || text_[pos_] == '-')) ++pos_;
      if (pos_ >= size_ || !(text_[pos_] >= '0' && text_[pos_] <= '9')) return fail("digit expected in exponent");
      while (pos_ < size_ && text_[pos_] >= '0' && text_[pos_] <= '9') ++pos_;
    }
    // strtod needs a terminated copy: the input is not NUL-terminated.
    const std::string digits(text_ + start, pos_ - start);
    out->type = Type::kNumber;
    out->number = std::strtod(digits.c_str(), nullptr);
    if (!std::isfinite(out->number)) return fail("number out of range");
    return true;
  }

  const char* text_;
  size_t size_;
  size_t pos_ = 0;
  std::string message_;
};

}  // namespace

const Value* Value::find(const char* key) const {
  if (type != Type::kObject) return nullptr;
  for (const auto& m : members) {
    if (m.first == key) return &m.second;
  }
  return nullptr;
}

bool parse(const char* text, size_t size, Value* out, std::string* error) {
  if (text == nullptr && size > 0) {
    if (error != nullptr) *error = "null input";
    return false;
  }
  *out = Value();
  Parser parser(text, size);
  return parser.run(out, error);
}

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      out.push_back('\\');
      out.push_back(c);
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      out += buf;
    } else {
      out.push_back(c);
    }
  }
  out.push_back('"');
  return out;
}

std::string number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}

}  // namespace xd::sim::json
