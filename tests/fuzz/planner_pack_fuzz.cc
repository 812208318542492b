// Fuzzes PlannerPack::open (and QuantizedMlp::validate through it) with arbitrary bytes, as
// they are and re-sealed with valid CRCs so the structural checks behind the CRCs are reached.
// Whatever open() accepts is then read in full: graph, schedule, golden rows, networks.
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <vector>

#include "xd/planners/planner_pack.h"
#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"

namespace {

void read_everything(const xd::planners::PlannerPack& pack) {
  float sum = 0.0f;
  const xd::planners::GraphView& g = pack.graph();
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e) sum += g.costs[e] + g.state(g.neighbors[e])[0];
  }
  for (float a : pack.alphas_cumprod()) sum += a;
  for (uint32_t i = 0; i < pack.golden_count(); ++i) {
    xd::planners::GoldenRecord r;
    if (pack.golden(i, &r) == xd::Status::kOk) sum += r.input[0] + r.float_output[r.float_output.size() - 1];
  }
  alignas(16) static uint8_t arena_buf[1 << 22];
  xd::Arena arena(arena_buf, sizeof(arena_buf));
  xd::planners::QuantizedMlp mlp;
  if (mlp.configure(pack.tdr_network(), arena, 1) == xd::Status::kOk) {
    float in[8] = {}, out[256];
    if (mlp.input_dim() <= 8 && mlp.output_dim() <= 256) (void)mlp.run(in, out, 1);
  }
  volatile float sink = sum;
  (void)sink;
}

void try_open(const uint8_t* data, size_t size) {
  std::vector<uint32_t> words((size + 3) / 4 + 1);
  memcpy(words.data(), data, size);
  xd::planners::PlannerPack pack;
  if (pack.open(xd::ByteSpan(reinterpret_cast<const uint8_t*>(words.data()), size)) == xd::Status::kOk) {
    read_everything(pack);
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try_open(data, size);
  if (size >= xd::kBlobHeaderBytes) {
    std::vector<uint8_t> sealed(data, data + size);
    xd::store_le32(&sealed[0], xd::planners::kPackMagic);
    xd::store_le16(&sealed[4], xd::planners::kPackVersion);
    xd::store_le32(&sealed[8], static_cast<uint32_t>(size));
    memset(&sealed[16], 0, 16);
    const uint16_t count = xd::load_le16(&sealed[6]);
    for (uint16_t i = 0; i < count && i < xd::kMaxBlobSections; ++i) {
      const size_t e = xd::kBlobHeaderBytes + xd::kBlobSectionEntryBytes * i;
      if (e + 16 > size) break;
      const uint32_t off = xd::load_le32(&sealed[e + 4]), len = xd::load_le32(&sealed[e + 8]);
      if (off <= size && len <= size - off) xd::store_le32(&sealed[e + 12], xd::crc32(&sealed[off], len));
    }
    xd::store_le32(&sealed[12], xd::blob_crc(sealed.data(), size));
    try_open(sealed.data(), sealed.size());
  }
  return 0;
}
