// The candump -L line format: exact text for known frames, and parse(format(f)) == f.
#include <gtest/gtest.h>
#include <stdio.h>
#include <string.h>

#include <fstream>
#include <string>

#include "xd/hal/candump_format.h"
#include "xd/hal/candump_log.h"
#include "xd/rtcore/random.h"

namespace xd::hal {
namespace {

CanFrame frame(uint32_t id, uint8_t flags, std::initializer_list<uint8_t> bytes) {
  CanFrame f;
  f.id = id;
  f.flags = flags;
  f.len = static_cast<uint8_t>(bytes.size());
  uint8_t i = 0;
  for (uint8_t b : bytes) f.data[i++] = b;
  return f;
}

std::string line_of(const CanFrame& f, uint64_t t_us) {
  char buf[kCandumpLineMaxBytes];
  const size_t n = format_candump_line(f, "vcan0", t_us, buf, sizeof(buf));
  return std::string(buf, n);
}

TEST(CandumpFormat, WritesTheCandumpLogSyntax) {
  // The same text `candump -L vcan0` prints for these frames (can-utils lib.c).
  EXPECT_EQ(line_of(frame(0x123, 0, {0xDE, 0xAD, 0xBE, 0xEF}), 1436509052249713ull),
            "(1436509052.249713) vcan0 123#DEADBEEF\n");
  EXPECT_EQ(line_of(frame(0x7, 0, {}), 5), "(0.000005) vcan0 007#\n");
  EXPECT_EQ(line_of(frame(0x1ABCDEF, kCanFlagExtended, {0x01}), 1000000),
            "(1.000000) vcan0 01ABCDEF#01\n");
  EXPECT_EQ(line_of(frame(0x190, kCanFlagFd | kCanFlagBrs, {0x11, 0x22}), 2000001),
            "(2.000001) vcan0 190##11122\n");
  EXPECT_EQ(line_of(frame(0x190, kCanFlagFd, {0xAB}), 2000001), "(2.000001) vcan0 190##0AB\n");
}

TEST(CandumpFormat, RefusesInvalidFramesAndSmallBuffers) {
  char buf[kCandumpLineMaxBytes];
  EXPECT_EQ(format_candump_line(frame(0x800, 0, {1}), "vcan0", 0, buf, sizeof(buf)), 0u);
  CanFrame nine = frame(0x1, 0, {1, 2, 3, 4, 5, 6, 7, 8});
  nine.len = 9;
  EXPECT_EQ(format_candump_line(nine, "vcan0", 0, buf, sizeof(buf)), 0u);
  EXPECT_EQ(format_candump_line(frame(0x1, 0, {1}), "", 0, buf, sizeof(buf)), 0u);
  EXPECT_EQ(format_candump_line(frame(0x1, 0, {1}), "vcan0", 0, buf, 10), 0u);
}

TEST(CandumpFormat, ParseInvertsFormatForRandomFrames) {
  Pcg32 rng(7, 3);
  const uint8_t fd_lengths[] = {0, 1, 8, 12, 16, 20, 24, 32, 48, 64};
  for (int i = 0; i < 2000; ++i) {
    CanFrame f;
    const bool fd = rng.bounded(2) == 1;
    const bool ext = rng.bounded(2) == 1;
    f.flags = static_cast<uint8_t>((fd ? kCanFlagFd : 0) | (ext ? kCanFlagExtended : 0) |
                                   (fd && rng.bounded(2) == 1 ? kCanFlagBrs : 0));
    f.id = rng.next_u32() & (ext ? kCanExtendedIdMask : kCanStandardIdMask);
    f.len = fd ? fd_lengths[rng.bounded(10)] : static_cast<uint8_t>(rng.bounded(9));
    for (uint8_t k = 0; k < f.len; ++k) f.data[k] = static_cast<uint8_t>(rng.next_u32());
    const uint64_t t_us = (static_cast<uint64_t>(rng.next_u32()) << 16) | rng.bounded(65536);
    const std::string text = line_of(f, t_us);
    ASSERT_FALSE(text.empty());
    CanFrame back;
    char ifname[16];
    ASSERT_EQ(parse_candump_line(text.data(), text.size(), &back, ifname, sizeof(ifname)), Status::kOk)
        << text;
    EXPECT_STREQ(ifname, "vcan0");
    EXPECT_EQ(back.id, f.id);
    EXPECT_EQ(back.flags, f.flags);
    ASSERT_EQ(back.len, f.len);
    EXPECT_EQ(memcmp(back.data, f.data, f.len), 0);
    EXPECT_EQ(back.timestamp_us, t_us);
  }
}

TEST(CandumpFormat, ParseRejectsMalformedLines) {
  const char* bad[] = {
      "", "(", "(1.5) vcan0 123#00", "(1.000000)vcan0 123#00", "(1.000000) vcan0 12#00",
      "(1.000000) vcan0 123#0", "(1.000000) vcan0 123#0G", "(1.000000) vcan0 800#00",
      "(1.000000) vcan0 123#001122334455667788", "(1.000000) vcan0 123##8", "(1.000000) vcan0 123##",
      "(1.000000) vcan0 123##1001122334455667788", "(1.000000)  123#00",
      "(1.000000) averyveryverylongname 123#00", "(1234567890123.000000) vcan0 123#00",
  };
  for (const char* text : bad) {
    CanFrame f;
    char ifname[16];
    EXPECT_EQ(parse_candump_line(text, strlen(text), &f, ifname, sizeof(ifname)), Status::kCorrupt)
        << "'" << text << "'";
  }
  const char ok[] = "(1.000000) can0 123#00\r\n";
  CanFrame f;
  char ifname[16];
  EXPECT_EQ(parse_candump_line(ok, strlen(ok), &f, ifname, sizeof(ifname)), Status::kOk);
  EXPECT_EQ(parse_candump_line(ok, strlen(ok), &f, ifname, 8), Status::kInvalidArgument);
}

TEST(CandumpLog, WritesOneParsableLinePerFrame) {
  const std::string path = testing::TempDir() + "/xd_candump_log_test.log";
  {
    CandumpLog log;
    ASSERT_EQ(log.open(path.c_str(), "vcan0"), Status::kOk);
    for (uint32_t i = 0; i < 10; ++i) {
      ASSERT_EQ(log.write(frame(0x100 + i, 0, {static_cast<uint8_t>(i)}), 1000000ull * i), Status::kOk);
    }
    EXPECT_EQ(log.write(frame(0x900, 0, {}), 0), Status::kInvalidArgument);
    EXPECT_EQ(log.lines(), 10u);
  }
  std::ifstream in(path);
  std::string line;
  uint32_t n = 0;
  while (std::getline(in, line)) {
    CanFrame f;
    char ifname[16];
    ASSERT_EQ(parse_candump_line(line.data(), line.size(), &f, ifname, sizeof(ifname)), Status::kOk);
    EXPECT_EQ(f.id, 0x100 + n);
    EXPECT_EQ(f.timestamp_us, 1000000ull * n);
    ++n;
  }
  EXPECT_EQ(n, 10u);
  remove(path.c_str());
}

// Linux candump prints the kernel's CANFD_FDF bit (4) in the FD flags digit: the HIL logs are
// full of "##5" lines (FDF | BRS), which `xdtool can decode` must read.
TEST(CandumpFormat, ParsesTheFdfBitLinuxCandumpPrints) {
  const char* text = "(1.000000) vcan0 190##5DEADBEEF";
  CanFrame f;
  char ifname[16];
  ASSERT_EQ(parse_candump_line(text, strlen(text), &f, ifname, sizeof(ifname)), Status::kOk);
  EXPECT_TRUE(f.is_fd());
  EXPECT_NE(f.flags & kCanFlagBrs, 0);
  EXPECT_EQ(f.len, 4);
}

}  // namespace
}  // namespace xd::hal
