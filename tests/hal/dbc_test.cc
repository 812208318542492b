// hal/can/xdiffuser.dbc must describe exactly what the codec does: every message and signal of
// the DBC is compared with the codec's own table (message_specs()), both ways. A small DBC
// parser is enough: we only read BO_, SG_ and the VFrameFormat attribute, in Vector's syntax.
#include <gtest/gtest.h>
#include <math.h>
#include <stdio.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "xd/hal/can_protocol.h"

namespace xd::hal::can {
namespace {

struct DbcSignal {
  std::string name;
  int start_bit = -1, bit_length = -1;
  bool little_endian = false, is_signed = false;
  double scale = 0, offset = 0, min = 0, max = 0;
  std::string unit;
};

struct DbcMessage {
  uint32_t id = 0;
  std::string name, sender;
  int length = 0;
  bool fd = false;
  std::vector<DbcSignal> signals;
};

std::vector<DbcMessage> parse_dbc(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  std::vector<DbcMessage> messages;
  std::map<uint32_t, int> frame_format;
  std::string line;
  while (std::getline(in, line)) {
    std::istringstream ls(line);
    std::string tag;
    ls >> tag;
    if (tag == "BO_") {
      DbcMessage m;
      std::string name;
      ls >> m.id >> name >> m.length >> m.sender;
      EXPECT_FALSE(name.empty());
      m.name = name.substr(0, name.size() - 1);  // drop ':'
      messages.push_back(m);
    } else if (tag == "SG_") {
      EXPECT_FALSE(messages.empty()) << "SG_ before BO_: " << line;
      if (messages.empty()) continue;
      DbcSignal s;
      char sign = 0, order = 0;
      char name[64] = {}, unit[32] = {};
      // " SG_ name : start|len@1- (scale,offset) [min|max] "unit" receivers"
      const int n = sscanf(line.c_str(), " SG_ %63s : %d|%d@%c%c (%lf,%lf) [%lf|%lf] \"%31[^\"]\"",
                           name, &s.start_bit, &s.bit_length, &order, &sign, &s.scale, &s.offset,
                           &s.min, &s.max, unit);
      const int n_no_unit = sscanf(line.c_str(), " SG_ %63s : %d|%d@%c%c (%lf,%lf) [%lf|%lf] \"\"",
                                   name, &s.start_bit, &s.bit_length, &order, &sign, &s.scale,
                                   &s.offset, &s.min, &s.max);
      EXPECT_TRUE(n == 10 || n_no_unit == 9) << "cannot parse: " << line;
      s.name = name;
      s.unit = n == 10 ? unit : "";
      s.little_endian = order == '1';
      s.is_signed = sign == '-';
      messages.back().signals.push_back(s);
    } else if (tag == "BA_") {
      std::string attr, bo;
      uint32_t id = 0;
      int value = 0;
      ls >> attr >> bo >> id >> value;
      if (attr == "\"VFrameFormat\"" && bo == "BO_") frame_format[id] = value;
    }
  }
  for (DbcMessage& m : messages) m.fd = frame_format.count(m.id) != 0 && frame_format[m.id] == 14;
  return messages;
}

// The DBC node name of vehicle v: "Vehicle" for vehicle 0, "Vehicle<v>" for the others.
std::string vehicle_node_name(uint32_t v) { return v == 0 ? "Vehicle" : "Vehicle" + std::to_string(v); }

// The codec spec a DBC message stands for, and the vehicle index of a per-vehicle message
// (name "<spec>_v<v>" for v > 0). Heartbeats are listed once per node in the DBC.
const MessageSpec* spec_for(const DbcMessage& m, uint32_t* expected_id, uint32_t* vehicle) {
  *vehicle = 0;
  for (const MessageSpec& spec : message_specs()) {
    const bool heartbeat = spec.id == kIdHeartbeatBase;
    if (heartbeat && m.name.rfind("Heartbeat_", 0) == 0) {
      const std::string node = m.name.substr(10);
      uint32_t node_id = node == "Planner" ? kNodePlanner : node == "Operator" ? kNodeOperator : 0;
      for (uint8_t v = 0; v < kMaxVehicles; ++v) {
        if (node == vehicle_node_name(v)) node_id = vehicle_node_id(v);
      }
      *expected_id = kIdHeartbeatBase + node_id;
      return node_id == 0 ? nullptr : &spec;
    }
    for (uint8_t v = 0; spec.per_vehicle && v < kMaxVehicles; ++v) {
      const std::string name =
          v == 0 ? std::string(spec.name) : std::string(spec.name) + "_v" + std::to_string(v);
      if (m.name == name) {
        *expected_id = vehicle_id(spec.id, v);
        *vehicle = v;
        return &spec;
      }
    }
  }
  return nullptr;
}

TEST(Dbc, EveryMessageAndSignalMatchesTheCodec) {
  const std::vector<DbcMessage> messages = parse_dbc(XD_DBC_PATH);
  ASSERT_EQ(messages.size(), (message_specs().size() - 1) * kMaxVehicles + 2 + kMaxVehicles)
      << "9 messages per vehicle + heartbeats of the planner, the operator and every vehicle";
  std::map<uint32_t, std::string> names_by_id;
  for (const DbcMessage& m : messages) {
    SCOPED_TRACE(m.name);
    EXPECT_TRUE(names_by_id.emplace(m.id, m.name).second) << "id listed twice";
    uint32_t expected_id = 0, vehicle = 0;
    const MessageSpec* spec = spec_for(m, &expected_id, &vehicle);
    ASSERT_NE(spec, nullptr) << "DBC message without a codec definition";
    EXPECT_EQ(m.id, expected_id);
    EXPECT_EQ(m.length, spec->length);
    EXPECT_EQ(m.fd, spec->fd);
    if (spec->id != kIdHeartbeatBase) {
      EXPECT_EQ(m.sender, std::string(spec->sender) == "Vehicle" ? vehicle_node_name(vehicle) : spec->sender);
    }
    ASSERT_EQ(m.signals.size(), spec->signals.size());
    for (size_t i = 0; i < m.signals.size(); ++i) {
      const DbcSignal& d = m.signals[i];
      const SignalSpec& s = spec->signals[i];
      SCOPED_TRACE(d.name);
      EXPECT_EQ(d.name, s.name);
      EXPECT_EQ(d.start_bit, s.start_bit);
      EXPECT_EQ(d.bit_length, s.bit_length);
      EXPECT_TRUE(d.little_endian);
      EXPECT_EQ(d.is_signed, s.is_signed);
      EXPECT_NEAR(d.scale, s.scale, 1e-9);
      EXPECT_EQ(d.offset, 0.0);
      EXPECT_NEAR(d.min, static_cast<double>(s.raw_min) * s.scale, 1e-6 * fabs(d.min) + 1e-9);
      EXPECT_NEAR(d.max, static_cast<double>(s.raw_max) * s.scale, 1e-6 * fabs(d.max) + 1e-9);
      EXPECT_EQ(d.unit, s.unit);
      EXPECT_LE(d.start_bit + d.bit_length, m.length * 8) << "signal past the frame end";
    }
  }
  // Both ways: every codec message of every vehicle has a DBC entry, and the decoder knows
  // every DBC id (and the vehicle index it stands for).
  for (const MessageSpec& spec : message_specs()) {
    for (uint8_t v = 0; v < (spec.per_vehicle ? kMaxVehicles : 1); ++v) {
      bool found = false;
      for (const DbcMessage& m : messages) {
        uint32_t id = 0, vehicle = 0;
        found = found || (spec_for(m, &id, &vehicle) == &spec && vehicle == v);
      }
      EXPECT_TRUE(found) << spec.name << " of vehicle " << int{v};
    }
  }
  for (uint8_t v = 0; v < kMaxVehicles; ++v) {
    EXPECT_TRUE(names_by_id.count(kIdHeartbeatBase + vehicle_node_id(v)) != 0)
        << "heartbeat of vehicle " << int{v};
  }
}

TEST(Dbc, SignalsOfAMessageDoNotOverlapAndEndWithIntegrityData) {
  for (const MessageSpec& spec : message_specs()) {
    SCOPED_TRACE(spec.name);
    std::vector<bool> used(spec.length * 8u, false);
    for (const SignalSpec& s : spec.signals) {
      for (int b = s.start_bit; b < s.start_bit + s.bit_length; ++b) {
        ASSERT_LT(b, spec.length * 8);
        EXPECT_FALSE(used[b]) << s.name << " overlaps at bit " << b;
        used[b] = true;
      }
    }
    const size_t n = spec.signals.size();
    EXPECT_STREQ(spec.signals[n - 2].name, "counter");
    EXPECT_EQ(spec.signals[n - 1].start_bit + spec.signals[n - 1].bit_length, spec.length * 8)
        << "the CRC is the last field";
  }
}

}  // namespace
}  // namespace xd::hal::can
