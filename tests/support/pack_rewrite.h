// Test support: a planner pack rewritten with another sampler section (pack_format.h: SMPL),
// with every other section copied byte for byte. Host tests only (allocates).
#pragma once
#include <cstdint>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "xd/planners/pack_format.h"
#include "xd/planners/planner_pack.h"
#include "xd/rtcore/blob.h"
#include "xd/rtcore/byte_reader.h"

namespace xd::test {

// The same pack with another sampler: version 1 (no SMPL section), or version 2 with an SMPL
// section of these timesteps (empty: the free schedule), folded flag and tuned waypoint
// guidance eta (0: none); META's
// default_ddim_steps becomes the schedule's length when it is fixed. Sections are copied as
// they are, so the networks, graph and schedule stay bit for bit.
inline std::string with_sampler(const std::vector<uint8_t>& pack, uint16_t version,
                                const std::vector<uint32_t>& timesteps, bool folded,
                                std::vector<uint8_t>* out, float guidance_scale = 0.0f) {
  planners::PlannerPack source;
  if (source.open(ByteSpan(pack.data(), pack.size())) != Status::kOk) return source.error();
  BlobReader blob;
  if (blob.open(ByteSpan(pack.data(), pack.size()), planners::kPackMagic, source.format_version()) !=
      Status::kOk) {
    return "blob";
  }
  std::vector<std::pair<uint32_t, std::vector<uint8_t>>> sections;
  for (uint16_t i = 0; i < blob.section_count(); ++i) {
    const BlobSection s = blob.section(i);
    if (s.type == planners::kSectionSampler) continue;
    sections.emplace_back(s.type, std::vector<uint8_t>(s.bytes.data(), s.bytes.data() + s.bytes.size()));
    if (s.type == planners::kSectionMeta && !timesteps.empty()) {
      store_le32(sections.back().second.data() + planners::kEnvNameBytes + 10 * 4,
                 static_cast<uint32_t>(timesteps.size()));  // default_ddim_steps
    }
  }
  if (version == planners::kPackVersion) {
    std::vector<uint8_t> smpl(planners::kSamplerHeaderBytes + 4 * timesteps.size());
    store_le32(smpl.data(), planners::kSamplerFormat);
    store_le32(smpl.data() + 4, folded ? planners::kSamplerFlagGuidanceFolded : 0u);
    store_le32(smpl.data() + 8, static_cast<uint32_t>(timesteps.size()));
    uint32_t guidance_bits = 0;
    memcpy(&guidance_bits, &guidance_scale, 4);
    store_le32(smpl.data() + 12, guidance_bits);
    for (size_t i = 0; i < timesteps.size(); ++i) store_le32(smpl.data() + 16 + 4 * i, timesteps[i]);
    sections.emplace_back(planners::kSectionSampler, std::move(smpl));
  }
  std::vector<size_t> lengths;
  for (const auto& s : sections) lengths.push_back(s.second.size());
  const uint16_t count = static_cast<uint16_t>(sections.size());
  std::vector<uint8_t> bytes(BlobWriter::required_bytes(lengths.data(), count));
  BlobWriter w(MutableByteSpan(bytes.data(), bytes.size()), planners::kPackMagic, version, count);
  for (const auto& s : sections) {
    if (w.add_section(s.first, s.second.data(), s.second.size()) != Status::kOk) return "add_section";
  }
  size_t total = 0;
  if (w.finish(&total) != Status::kOk) return "finish";
  bytes.resize(total);
  *out = std::move(bytes);
  return "";
}

}  // namespace xd::test
