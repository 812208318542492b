// The one bounded file reader of the host tools (`xdtool inspect /tmp` aborted, `inspect
// /dev/zero` hung while its memory grew, a 200 MB problem file was read whole first).
#include "xd/host/file_reader.h"

#include "xd/host/atomic_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <string>

namespace xd::host {
namespace {

std::string temp_path(const char* name) {
  const char* dir = getenv("TMPDIR");
  return std::string(dir != nullptr ? dir : "/tmp") + "/xd_file_reader_" + std::to_string(getpid()) + "_" +
         name;
}

TEST(FileReader, ReadsARegularFileWhole) {
  const std::string path = temp_path("ok");
  ASSERT_EQ(write_file_atomically(path, "hello", 5), "");
  std::vector<uint8_t> bytes;
  EXPECT_EQ(read_whole_file(path, 5, &bytes), "");
  EXPECT_EQ(std::string(bytes.begin(), bytes.end()), "hello");
  unlink(path.c_str());
}

TEST(FileReader, RefusesDirectoriesDevicesAndFifosBeforeReading) {
  std::vector<uint8_t> bytes;
  EXPECT_NE(read_whole_file("/tmp", 1 << 20, &bytes).find("is a directory"), std::string::npos);
  EXPECT_NE(read_whole_file("/dev/zero", 1 << 20, &bytes).find("is a character device"), std::string::npos);
  EXPECT_TRUE(bytes.empty());
  const std::string fifo = temp_path("fifo");
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_NE(read_whole_file(fifo, 1 << 20, &bytes).find("is a FIFO"),
            std::string::npos);  // and does not block
  unlink(fifo.c_str());
  EXPECT_NE(read_whole_file(temp_path("missing"), 1 << 20, &bytes).find("cannot open"), std::string::npos);
}

TEST(FileReader, RefusesAFileOverTheLimitWithoutReadingIt) {
  const std::string path = temp_path("big");
  FILE* f = fopen(path.c_str(), "w");
  ASSERT_NE(f, nullptr);
  ASSERT_EQ(ftruncate(fileno(f), 200 << 20), 0);  // 200 MB, sparse: nothing to read
  fclose(f);
  std::vector<uint8_t> bytes;
  const std::string why = read_whole_file(path, kMaxProblemFileBytes, &bytes);
  EXPECT_NE(why.find("209715200 bytes, over the limit of 16777216 bytes"), std::string::npos) << why;
  EXPECT_TRUE(bytes.empty());
  unlink(path.c_str());
}

}  // namespace
}  // namespace xd::host
