// GraphView: the zero-copy view of a planner pack's connectivity graph (paper Algorithm 1).
// Vertices are dataset states in the original state space, with their TDR embeddings; edges
// are undirected and stored in both directions in CSR form, with cost = TDR distance.
// The pack reader fills it after validating every count and index; it owns nothing.
#pragma once
#include <stdint.h>

#include "xd/rtcore/span.h"

namespace xd::planners {

struct GraphView {
  uint32_t vertex_count = 0;
  uint32_t state_dim = 0;            // e.g. 2 for the point maze (x, y in metres)
  uint32_t embed_dim = 0;            // TDR dimension d, e.g. 32
  Span<const float> states;          // vertex_count x state_dim, row-major
  Span<const float> embeddings;      // vertex_count x embed_dim, row-major
  Span<const uint32_t> row_offsets;  // vertex_count + 1; edges of v are [row_offsets[v], row_offsets[v+1])
  Span<const uint32_t> neighbors;    // edge targets, each < vertex_count
  Span<const float> costs;           // edge costs, finite and >= 0, same length as neighbors

  uint32_t edge_count() const { return static_cast<uint32_t>(neighbors.size()); }
  const float* state(uint32_t v) const { return states.data() + static_cast<size_t>(v) * state_dim; }
  const float* embedding(uint32_t v) const { return embeddings.data() + static_cast<size_t>(v) * embed_dim; }
};

}  // namespace xd::planners
