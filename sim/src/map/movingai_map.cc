#include "xd/sim/movingai_map.h"

#include <cmath>
#include <vector>

#include "xd/host/file_reader.h"

namespace xd::sim {
namespace {

Status fail(std::string* error, Status status, const std::string& why) {
  if (error != nullptr) *error = why;
  return status;
}

// Splits off one line (without \n or \r\n); false at the end of the text.
bool next_line(const char* text, size_t size, size_t* pos, std::string* line) {
  if (*pos >= size) return false;
  size_t end = *pos;
  while (end < size && text[end] != '\n') ++end;
  size_t stop = end;
  if (stop > *pos && text[stop - 1] == '\r') --stop;
  line->assign(text + *pos, stop - *pos);
  *pos = end < size ? end + 1 : end;
  return true;
}

// "<name> <positive integer>" with the integer at most limit.
bool header_number(const std::string& line, const char* name, int64_t limit, int64_t* out) {
  const std::string prefix = std::string(name) + " ";
  if (line.compare(0, prefix.size(), prefix) != 0 || line.size() == prefix.size() ||
      line.size() > prefix.size() + 9) {
    return false;
  }
  int64_t v = 0;
  for (size_t k = prefix.size(); k < line.size(); ++k) {
    if (line[k] < '0' || line[k] > '9') return false;
    v = v * 10 + (line[k] - '0');
  }
  if (v <= 0 || v > limit) return false;
  *out = v;
  return true;
}

}  // namespace

Status parse_movingai_map(const char* text, size_t size, double cell_m, OccupancyMap* out,
                          std::string* error) {
  if (out == nullptr || (text == nullptr && size > 0)) return Status::kInvalidArgument;
  size_t pos = 0;
  std::string line;
  int line_no = 0;
  auto header = [&](const char* what) -> Status {
    if (!next_line(text, size, &pos, &line)) {
      return fail(error, Status::kTruncated, "the file ends before the \"" + std::string(what) + "\" line");
    }
    ++line_no;
    return Status::kOk;
  };
  XD_RETURN_IF_ERROR(header("type"));
  if (line != "type octile") {
    return fail(error, Status::kCorrupt,
                "line 1: expected \"type octile\", not \"" + line.substr(0, 40) + "\"");
  }
  int64_t height = 0, width = 0;
  XD_RETURN_IF_ERROR(header("height"));
  if (!header_number(line, "height", kMaxMapCells, &height)) {
    return fail(error, Status::kCorrupt, "line 2: expected \"height N\" with N a positive number");
  }
  XD_RETURN_IF_ERROR(header("width"));
  if (!header_number(line, "width", kMaxMapCells, &width)) {
    return fail(error, Status::kCorrupt, "line 3: expected \"width N\" with N a positive number");
  }
  const std::string bad = map_geometry_error(width, height, cell_m, 0.0, 0.0);
  if (!bad.empty()) {
    return fail(error, std::isfinite(cell_m) && cell_m > 0 ? Status::kOutOfRange : Status::kInvalidArgument,
                bad);
  }
  XD_RETURN_IF_ERROR(header("map"));
  if (line != "map") return fail(error, Status::kCorrupt, "line 4: expected \"map\"");

  OccupancyMap map;
  map.width = static_cast<int>(width);
  map.height = static_cast<int>(height);
  map.resolution_m = cell_m;
  map.origin_m = {0.0f, 0.0f};
  map.cells.assign(static_cast<size_t>(width * height), MapCell::kOccupied);
  for (int64_t r = 0; r < height; ++r) {
    if (!next_line(text, size, &pos, &line)) {
      return fail(
          error, Status::kTruncated,
          "the map has " + std::to_string(r) + " rows but the header says height " + std::to_string(height));
    }
    ++line_no;
    if (static_cast<int64_t>(line.size()) != width) {
      return fail(error, Status::kCorrupt,
                  "line " + std::to_string(line_no) + ": " + std::to_string(line.size()) +
                      " characters but the header says width " + std::to_string(width));
    }
    MapCell* dst = &map.cells[static_cast<size_t>(height - 1 - r) * width];  // the first row is the top
    for (int64_t c = 0; c < width; ++c) {
      const char ch = line[static_cast<size_t>(c)];
      if (ch == '.' || ch == 'G' || ch == 'S') {
        dst[c] = MapCell::kFree;
      } else if (ch == '@' || ch == 'O' || ch == 'T' || ch == 'W') {
        dst[c] = MapCell::kOccupied;
      } else {
        return fail(error, Status::kCorrupt,
                    "line " + std::to_string(line_no) + ", column " + std::to_string(c + 1) +
                        ": unknown terrain (byte " + std::to_string(static_cast<unsigned char>(ch)) + ")");
      }
    }
  }
  while (next_line(text, size, &pos, &line)) {
    ++line_no;
    if (!line.empty()) {
      return fail(error, Status::kCorrupt,
                  "line " + std::to_string(line_no) + ": more rows than the header's height " +
                      std::to_string(height));
    }
  }
  *out = std::move(map);
  return Status::kOk;
}

Status read_movingai_map(const std::string& path, double cell_m, OccupancyMap* out, std::string* error) {
  std::vector<uint8_t> text;
  std::string why = host::read_whole_file(path, kMaxMovingAiFileBytes, &text);
  if (!why.empty()) return fail(error, Status::kIoError, why);
  const Status s =
      parse_movingai_map(reinterpret_cast<const char*>(text.data()), text.size(), cell_m, out, &why);
  if (s != Status::kOk) return fail(error, s, path + ": " + why);
  return Status::kOk;
}

}  // namespace xd::sim
