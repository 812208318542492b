// Fuzzes the planner from its pack: PlannerPack::open (and QuantizedMlp::validate through it),
// then, on whatever open() accepts, Planner::configure and plan() end to end.
//
// Two ways in:
//   - the input as it is and, when open() refuses it, re-sealed with valid CRCs, so the
//     structural checks behind the CRCs are reached whatever the mutation did (an input that
//     opens as it is already has valid CRCs: re-sealing it would only repeat the same calls);
//   - a structure-aware mutator (LLVMFuzzerCustomMutator): on a blob it mutates inside one
//     section (or, 1 time in 8, the header and section table) and re-seals its CRCs, so the
//     seeds (synthetic packs of a few KB from the real exporter, tests/fuzz/corpus) are mutated
//     deep inside their networks, graph and schedule instead of being rejected at the first CRC.
// plan() runs under a budget on a clock that counts its own reads, so every input is bounded.
// A pack of 5-12 KB costs about 0.1-0.3 ms per input here, so the fuzzer makes thousands of
// executions per second; most of that is the CRC passes (every open() checks them) and plan().
#include <stddef.h>
#include <stdint.h>
#include <string.h>

#include <memory>
#include <vector>

#include "xd/planners/planner_pack.h"
#include "xd/planners/xdiffuser_planner.h"
#include "xd/rtcore/byte_reader.h"
#include "xd/rtcore/hash.h"

extern "C" size_t LLVMFuzzerMutate(uint8_t* data, size_t size, size_t max_size);

namespace {

constexpr size_t kArenaBytes = size_t{32} << 20;
constexpr size_t kRawBytesMax = 16384;

// Time = the number of reads: deadlines land at a fixed point of the call, on any machine.
struct ReadCountingClock final : xd::Clock {
  mutable uint64_t reads = 0;
  uint64_t now_us() const override { return reads++; }
};

void read_everything(const xd::planners::PlannerPack& pack) {
  float sum = 0.0f;
  const xd::planners::GraphView& g = pack.graph();
  for (uint32_t v = 0; v < g.vertex_count; ++v) {
    for (uint32_t e = g.row_offsets[v]; e < g.row_offsets[v + 1]; ++e) sum += g.costs[e] + g.state(g.neighbors[e])[0];
  }
  for (float a : pack.alphas_cumprod()) sum += a;
  for (uint32_t t : pack.sampler().timesteps) sum += pack.alphas_cumprod()[t];
  for (uint32_t i = 0; i < pack.golden_count(); ++i) {
    xd::planners::GoldenRecord r;
    if (pack.golden(i, &r) == xd::Status::kOk) sum += r.input[0] + r.float_output[r.float_output.size() - 1];
  }
  volatile float sink = sum;
  (void)sink;
}

// configure() and one plan per method, from the first graph vertex to the last.
void plan_on(xd::ByteSpan bytes) {
  alignas(16) static uint8_t arena_buf[kArenaBytes];
  xd::planners::PlannerConfig config;
  config.max_candidates = 2;
  size_t need = 0;
  if (xd::planners::Planner::arena_bytes(bytes, config, &need) != xd::Status::kOk || need > kArenaBytes) return;
  xd::Arena arena(arena_buf, sizeof(arena_buf));
  xd::planners::Planner planner;
  if (planner.configure(bytes, arena, config) != xd::Status::kOk) return;
  const xd::planners::GraphView& g = planner.pack().graph();
  if (g.vertex_count == 0) return;
  xd::planners::PlanRequest request;
  const uint32_t dim = planner.pack().meta().state_dim;
  memcpy(request.start, g.state(0), sizeof(float) * dim);
  memcpy(request.goal, g.state(g.vertex_count - 1), sizeof(float) * dim);
  request.link_k = 8;
  request.ddim_steps = planner.pack().sampler().fixed_schedule() ? 0 : 2;  // a student runs its own
  request.candidates = 2;
  ReadCountingClock clock;
  for (xd::planners::Method m : {xd::planners::Method::kXDiffuser, xd::planners::Method::kCompositionalDiffusion,
                                 xd::planners::Method::kGraphOnly}) {
    request.method = m;
    xd::Budget budget;
    budget.clock = &clock;
    budget.deadline = xd::Deadline{clock.now_us() + 4000};
    budget.max_iterations = 2000;
    xd::planners::Plan plan;
    if (planner.plan(request, budget, &plan) == xd::Status::kOk && plan.steps > 0) {
      volatile float sink = plan.state(plan.steps - 1)[0];
      (void)sink;
    }
  }
}

// True when open() accepted the bytes (then they were read and planned on).
bool try_open(const uint8_t* data, size_t size) {
  // A 4-byte-aligned copy, not zero-filled first (the pack reader reads only the size bytes).
  const std::unique_ptr<uint32_t[]> words(new uint32_t[(size + 3) / 4 + 1]);
  if (size > 0) memcpy(words.get(), data, size);  // libFuzzer may pass null for size 0
  const xd::ByteSpan bytes(reinterpret_cast<const uint8_t*>(words.get()), size);
  xd::planners::PlannerPack pack;
  if (pack.open(bytes) != xd::Status::kOk) return false;
  read_everything(pack);
  plan_on(bytes);
  return true;
}

// Rewrites magic, version, total size and the CRCs so the blob passes the envelope checks:
// every section's CRC, or only section `only`'s when the caller changed nothing else.
void reseal(uint8_t* blob, size_t size, int only = -1) {
  xd::store_le32(&blob[0], xd::planners::kPackMagic);
  // Version 1 stays 1 (no SMPL section expected), anything else becomes the current version.
  const uint16_t version = xd::load_le16(&blob[4]);
  xd::store_le16(&blob[4],
                 version == xd::planners::kPackVersionNoSampler ? version : xd::planners::kPackVersion);
  xd::store_le32(&blob[8], static_cast<uint32_t>(size));
  memset(&blob[16], 0, 16);
  const uint16_t count = xd::load_le16(&blob[6]);
  for (uint16_t i = 0; i < count && i < xd::kMaxBlobSections; ++i) {
    if (only >= 0 && i != only) continue;
    const size_t e = xd::kBlobHeaderBytes + xd::kBlobSectionEntryBytes * i;
    if (e + 16 > size) break;
    const uint32_t off = xd::load_le32(&blob[e + 4]), len = xd::load_le32(&blob[e + 8]);
    if (off <= size && len <= size - off) xd::store_le32(&blob[e + 12], xd::crc32(&blob[off], len));
  }
  xd::store_le32(&blob[12], xd::blob_crc(blob, size));
}

}  // namespace

extern "C" size_t LLVMFuzzerCustomMutator(uint8_t* data, size_t size, size_t max_size, unsigned int seed) {
  if (size < xd::kBlobHeaderBytes || xd::load_le32(data) != xd::planners::kPackMagic) {
    // Arbitrary bytes: let them grow to 16 KiB at most (past the header and section table they
    // only cost CRC time; the packs keep their size below).
    const size_t cap = size > kRawBytesMax ? size : kRawBytesMax;
    return LLVMFuzzerMutate(data, size, max_size < cap ? max_size : cap);
  }
  int mutated_section = -1;
  const uint16_t count = xd::load_le16(&data[6]);
  const size_t table_end = xd::kBlobHeaderBytes + xd::kBlobSectionEntryBytes * count;
  if (count == 0 || count > xd::kMaxBlobSections || table_end > size || seed % 8 == 0) {
    // The header and the section table (offsets, lengths, types), size kept.
    const size_t n = table_end <= size ? table_end : size;
    (void)LLVMFuzzerMutate(data + 6, n - 6, n - 6);
  } else {
    // Inside one section, in place: its length (and every other offset) stays valid.
    mutated_section = static_cast<int>((seed / 8) % count);
    const size_t e = xd::kBlobHeaderBytes + xd::kBlobSectionEntryBytes * mutated_section;
    const uint32_t off = xd::load_le32(&data[e + 4]), len = xd::load_le32(&data[e + 8]);
    if (off < size && len > 0 && len <= size - off) {
      // Mutate a window of at most 4 KiB somewhere in the section, so big sections (the
      // networks, the graph) are reached everywhere, not only at their start.
      const size_t window = len < 4096 ? len : 4096;
      const size_t at = off + (len > window ? (seed * 2654435761u) % (len - window + 1) : 0);
      (void)LLVMFuzzerMutate(data + at, window, window);
    }
  }
  reseal(data, size, mutated_section);
  return size;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (!try_open(data, size) && size >= xd::kBlobHeaderBytes) {
    std::vector<uint8_t> sealed(data, data + size);
    reseal(sealed.data(), size);
    // Refused with its envelope already valid: the sealed copy is the same bytes.
    if (memcmp(sealed.data(), data, size) != 0) try_open(sealed.data(), sealed.size());
  }
  return 0;
}
