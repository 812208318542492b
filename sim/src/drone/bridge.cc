// The procedural bridge: parts from the seed, then the face-gridded mesh of every part.
#include "xd/sim/bridge.h"

#include <math.h>
#include <stdarg.h>

#include <algorithm>
#include <cstdio>
#include <string>

#include "xd/host/atomic_file.h"
#include "xd/rtcore/random.h"

namespace xd::sim {
namespace {

// A square-section member from a to b (a truss bar, a chord).
ConvexPart member(Vec3 a, Vec3 b, float half_section_m, const char* kind) {
  ConvexPart part;
  part.kind = kind;
  part.center = 0.5f * (a + b);
  const Vec3 d = b - a;
  const float length = norm(d);
  const Vec3 u = (1.0f / length) * d;
  // Any vector not parallel to u gives the second axis; the bridge lies in x-z and x planes.
  const Vec3 helper = fabsf(u.y) < 0.9f ? Vec3{0, 1, 0} : Vec3{1, 0, 0};
  Vec3 v = cross(helper, u);
  v = (1.0f / norm(v)) * v;
  const Vec3 w = cross(u, v);
  part.axes = {u, v, w};
  part.half_extent_m = {0.5f * length, half_section_m, half_section_m};
  return part;
}

ConvexPart box(Vec3 lo, Vec3 hi, const char* kind) {
  ConvexPart part;
  part.kind = kind;
  part.center = 0.5f * (lo + hi);
  part.half_extent_m = 0.5f * (hi - lo);
  return part;
}

int cell_count(float length_m, float cell_m) {
  const int n = static_cast<int>(ceilf(length_m / cell_m));
  return n < 1 ? 1 : n;
}

float component(Vec3 v, int k) { return k == 0 ? v.x : (k == 1 ? v.y : v.z); }

// Six faces, each an nu x nv grid of quads (two triangles each), outward counter-clockwise.
void append_part_mesh(const ConvexPart& part, uint32_t part_index, float cell_m, TriangleMesh* mesh) {
  for (int k = 0; k < 3; ++k) {
    for (int sign = -1; sign <= 1; sign += 2) {
      const int i = (k + 1) % 3, j = (k + 2) % 3;
      // (axes[i] x axes[j]) = axes[k]; for the negative face swap i and j.
      const int ui = sign > 0 ? i : j, vj = sign > 0 ? j : i;
      const float hu = component(part.half_extent_m, ui), hv = component(part.half_extent_m, vj);
      const float hk = component(part.half_extent_m, k);
      const int nu = cell_count(2.0f * hu, cell_m), nv = cell_count(2.0f * hv, cell_m);
      const uint32_t base = static_cast<uint32_t>(mesh->vertices.size());
      const Vec3 face_center = part.center + (static_cast<float>(sign) * hk) * part.axes[k];
      for (int b = 0; b <= nv; ++b) {
        for (int a = 0; a <= nu; ++a) {
          const float s = -hu + 2.0f * hu * static_cast<float>(a) / static_cast<float>(nu);
          const float t = -hv + 2.0f * hv * static_cast<float>(b) / static_cast<float>(nv);
          mesh->vertices.push_back(face_center + s * part.axes[ui] + t * part.axes[vj]);
          mesh->vertex_part.push_back(part_index);
        }
      }
      const auto id = [&](int a, int b) { return base + static_cast<uint32_t>(b * (nu + 1) + a); };
      for (int b = 0; b < nv; ++b) {
        for (int a = 0; a < nu; ++a) {
          mesh->triangles.push_back({id(a, b), id(a + 1, b), id(a + 1, b + 1)});
          mesh->triangles.push_back({id(a, b), id(a + 1, b + 1), id(a, b + 1)});
        }
      }
    }
  }
}

Status fail_io(const std::string& path, const char* what, std::string* error) {
  if (error != nullptr) *error = path + ": " + what;
  return Status::kIoError;
}

// printf into a growing text (the numbers of one line at most: 256 bytes are plenty).
__attribute__((format(printf, 2, 3))) void appendf(std::string* text, const char* format, ...) {
  char line[256];
  va_list args;
  va_start(args, format);
  const int n = std::vsnprintf(line, sizeof(line), format, args);
  va_end(args);
  if (n > 0) text->append(line, std::min(static_cast<size_t>(n), sizeof(line) - 1));
}

// The whole text, atomically (host/atomic_file.h); the reason on failure.
Status write_text(const std::string& path, const std::string& text, std::string* error) {
  const std::string why = host::write_file_atomically(path, text);
  if (why.empty()) return Status::kOk;
  if (error != nullptr) *error = why;
  return Status::kIoError;
}

}  // namespace

std::array<Vec3, 8> ConvexPart::corners() const {
  std::array<Vec3, 8> out;
  for (int c = 0; c < 8; ++c) {
    const float sx = (c & 1) ? 1.0f : -1.0f, sy = (c & 2) ? 1.0f : -1.0f, sz = (c & 4) ? 1.0f : -1.0f;
    out[c] = center + (sx * half_extent_m.x) * axes[0] + (sy * half_extent_m.y) * axes[1] +
             (sz * half_extent_m.z) * axes[2];
  }
  return out;
}

Vec3 ConvexPart::support(Vec3 d) const {
  Vec3 p = center;
  for (int k = 0; k < 3; ++k) {
    const float h = component(half_extent_m, k);
    p = p + (dot(d, axes[k]) >= 0.0f ? h : -h) * axes[k];
  }
  return p;
}

bool ConvexPart::contains(Vec3 p, float margin_m) const {
  const Vec3 r = p - center;
  for (int k = 0; k < 3; ++k) {
    if (fabsf(dot(r, axes[k])) >= component(half_extent_m, k) - margin_m) return false;
  }
  return true;
}

void ConvexPart::aabb(Vec3* lo, Vec3* hi) const {
  Vec3 extent;
  for (int k = 0; k < 3; ++k) {
    const float h = component(half_extent_m, k);
    extent.x += h * fabsf(axes[k].x);
    extent.y += h * fabsf(axes[k].y);
    extent.z += h * fabsf(axes[k].z);
  }
  *lo = center - extent;
  *hi = center + extent;
}

Status generate_bridge(const BridgeParams& params, Bridge* out) {
  if (!(params.world_size_m >= 6.0f && params.world_size_m <= 100.0f) ||
      !(params.mesh_cell_m >= 0.05f && params.mesh_cell_m <= 10.0f) || out == nullptr) {
    return Status::kInvalidArgument;
  }
  Pcg32 rng(params.seed, 0xb71d9e);
  const auto uniform = [&](float lo, float hi) { return lo + (hi - lo) * rng.uniform_f(); };
  const float size = params.world_size_m;
  const float span = uniform(0.70f, 0.82f) * size;
  const float x0 = 0.5f * (size - span), x1 = x0 + span;
  const float yc = 0.5f * size;
  const float half_width = uniform(1.0f, 1.3f) * size / 10.0f;
  const float deck_top = uniform(0.40f, 0.48f) * size;
  const float deck_thick = 0.3f * size / 10.0f;
  const float deck_bottom = deck_top - deck_thick;
  const float truss_height = uniform(1.3f, 1.8f) * size / 10.0f;
  const int pier_count = 2 + static_cast<int>(rng.bounded(2));
  const int panels = 4 + static_cast<int>(rng.bounded(3));

  Bridge bridge;
  bridge.params = params;
  std::vector<ConvexPart>& parts = bridge.parts;
  parts.push_back(box({x0, yc - half_width, deck_bottom}, {x1, yc + half_width, deck_top}, "deck"));
  // Girders under the deck, inset from its edges.
  const float girder_depth = 0.35f * size / 10.0f, girder_half = 0.1f * size / 10.0f;
  for (int side = -1; side <= 1; side += 2) {
    const float y = yc + static_cast<float>(side) * 0.6f * half_width;
    parts.push_back(box({x0 + 0.2f, y - girder_half, deck_bottom - girder_depth},
                        {x1 - 0.2f, y + girder_half, deck_bottom}, "girder"));
  }
  // Piers: evenly spaced, inside the span, from the ground to the girders.
  const float pier_half_x = 0.3f * size / 10.0f, pier_half_y = 0.75f * half_width;
  for (int p = 0; p < pier_count; ++p) {
    const float x = x0 + span * (static_cast<float>(p) + 1.0f) / (static_cast<float>(pier_count) + 1.0f);
    parts.push_back(box({x - pier_half_x, yc - pier_half_y, 0.0f},
                        {x + pier_half_x, yc + pier_half_y, deck_bottom - girder_depth}, "pier"));
  }
  // A Warren truss with verticals on both sides of the deck.
  const float bar = 0.07f * size / 10.0f;
  for (int side = -1; side <= 1; side += 2) {
    const float y = yc + static_cast<float>(side) * (half_width - bar);
    const float panel = span / static_cast<float>(panels);
    parts.push_back(member({x0, y, deck_top + truss_height}, {x1, y, deck_top + truss_height}, bar, "chord"));
    for (int k = 0; k <= panels; ++k) {
      const float x = x0 + panel * static_cast<float>(k);
      parts.push_back(member({x, y, deck_top}, {x, y, deck_top + truss_height}, bar, "vertical"));
      if (k < panels) {
        const bool rising = (k % 2) == 0;
        parts.push_back(member({x, y, rising ? deck_top : deck_top + truss_height},
                               {x + panel, y, rising ? deck_top + truss_height : deck_top}, bar, "diagonal"));
      }
    }
  }
  for (uint32_t p = 0; p < parts.size(); ++p) append_part_mesh(parts[p], p, params.mesh_cell_m, &bridge.mesh);
  *out = std::move(bridge);
  return Status::kOk;
}

bool vertex_inside_other_part(const Bridge& bridge, uint32_t v, float margin_m) {
  const Vec3 p = bridge.mesh.vertices[v];
  for (uint32_t k = 0; k < bridge.parts.size(); ++k) {
    if (k != bridge.mesh.vertex_part[v] && bridge.parts[k].contains(p, margin_m)) return true;
  }
  return false;
}

Status write_off(const TriangleMesh& mesh, const std::string& path, std::string* error) {
  std::string text;
  appendf(&text, "OFF\n%zu %zu 0\n", mesh.vertices.size(), mesh.triangles.size());
  for (const Vec3& v : mesh.vertices) appendf(&text, "%.6g %.6g %.6g\n", v.x, v.y, v.z);
  for (const auto& t : mesh.triangles) appendf(&text, "3 %u %u %u\n", t[0], t[1], t[2]);
  return write_text(path, text, error);
}

Status write_obj(const TriangleMesh& mesh, const std::string& path, std::string* error) {
  std::string text;
  appendf(&text, "# xdiffuser procedural bridge: %zu vertices, %zu triangles\n", mesh.vertices.size(),
          mesh.triangles.size());
  for (const Vec3& v : mesh.vertices) appendf(&text, "v %.6g %.6g %.6g\n", v.x, v.y, v.z);
  for (const auto& t : mesh.triangles) appendf(&text, "f %u %u %u\n", t[0] + 1, t[1] + 1, t[2] + 1);
  return write_text(path, text, error);
}

Status read_off(const std::string& path, TriangleMesh* out, std::string* error) {
  FILE* f = std::fopen(path.c_str(), "r");
  if (f == nullptr) return fail_io(path, "cannot open", error);
  TriangleMesh mesh;
  char magic[4] = {0};
  unsigned long nv = 0, nt = 0, ne = 0;
  bool ok = std::fscanf(f, "%3s %lu %lu %lu", magic, &nv, &nt, &ne) == 4 && std::string(magic) == "OFF" &&
            nv < (1ul << 26) && nt < (1ul << 27);
  for (unsigned long i = 0; ok && i < nv; ++i) {
    Vec3 v;
    ok = std::fscanf(f, "%f %f %f", &v.x, &v.y, &v.z) == 3 && isfinite(v.x) && isfinite(v.y) && isfinite(v.z);
    mesh.vertices.push_back(v);
  }
  for (unsigned long i = 0; ok && i < nt; ++i) {
    unsigned n = 0, a = 0, b = 0, c = 0;
    ok = std::fscanf(f, "%u %u %u %u", &n, &a, &b, &c) == 4 && n == 3 && a < nv && b < nv && c < nv;
    mesh.triangles.push_back({a, b, c});
  }
  std::fclose(f);
  if (!ok) {
    if (error != nullptr) *error = path + ": not a triangle OFF file (or a bad count or index)";
    return Status::kCorrupt;
  }
  mesh.vertex_part.assign(mesh.vertices.size(), 0);
  *out = std::move(mesh);
  return Status::kOk;
}

Status write_parts(const std::vector<ConvexPart>& parts, const std::string& path, std::string* error) {
  std::string text = "# oriented boxes: kind center(3) axis0(3) axis1(3) axis2(3) half_extent(3), metres\n";
  for (const ConvexPart& p : parts) {
    appendf(&text, "%s %.6g %.6g %.6g", p.kind, p.center.x, p.center.y, p.center.z);
    for (const Vec3& a : p.axes) appendf(&text, "  %.6g %.6g %.6g", a.x, a.y, a.z);
    appendf(&text, "  %.6g %.6g %.6g\n", p.half_extent_m.x, p.half_extent_m.y, p.half_extent_m.z);
  }
  return write_text(path, text, error);
}

}  // namespace xd::sim
