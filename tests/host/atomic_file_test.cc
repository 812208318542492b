// The atomic writer: a failed write leaves the previous file untouched and no temporary behind;
// devices are written in place and their errors reported.
#include "xd/host/atomic_file.h"

#include <dirent.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "xd/host/file_reader.h"

namespace xd::host {
namespace {

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* tmp = getenv("TMPDIR");
    dir_ = std::string(tmp != nullptr ? tmp : "/tmp") + "/xd_atomic_XXXXXX";
    ASSERT_NE(mkdtemp(&dir_[0]), nullptr);
  }
  void TearDown() override {
    for (const std::string& name : entries()) unlink((dir_ + "/" + name).c_str());
    rmdir(dir_.c_str());
  }
  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    DIR* d = opendir(dir_.c_str());
    if (d == nullptr) return names;
    while (dirent* e = readdir(d)) {
      const std::string name = e->d_name;
      if (name != "." && name != "..") names.push_back(name);
    }
    closedir(d);
    return names;
  }
  std::string content(const std::string& path) const {
    std::vector<uint8_t> bytes;
    EXPECT_EQ(read_whole_file(path, 1 << 20, &bytes), "");
    return std::string(bytes.begin(), bytes.end());
  }
  std::string dir_;
};

TEST_F(AtomicFileTest, WritesANewFileAndReplacesAnOldOne) {
  const std::string path = dir_ + "/out.json";
  ASSERT_EQ(write_file_atomically(path, std::string("first")), "");
  EXPECT_EQ(content(path), "first");
  ASSERT_EQ(write_file_atomically(path, std::string("second, longer")), "");
  EXPECT_EQ(content(path), "second, longer");
  EXPECT_EQ(entries(), std::vector<std::string>{"out.json"});  // no temporary left
}

TEST_F(AtomicFileTest, KeepsTheModeOfAReplacedFile) {
  const std::string path = dir_ + "/run.sh";
  ASSERT_EQ(write_file_atomically(path, std::string("a")), "");
  ASSERT_EQ(chmod(path.c_str(), 0750), 0);
  ASSERT_EQ(write_file_atomically(path, std::string("b")), "");
  struct stat st;
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0750u);
}

TEST_F(AtomicFileTest, ReplacesTheFileALinkNamesAndKeepsTheLink) {
  const std::string real = dir_ + "/real.txt", link = dir_ + "/link.txt";
  ASSERT_EQ(write_file_atomically(real, std::string("old")), "");
  ASSERT_EQ(symlink(real.c_str(), link.c_str()), 0);
  ASSERT_EQ(write_file_atomically(link, std::string("new")), "");
  struct stat st;
  ASSERT_EQ(lstat(link.c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  EXPECT_EQ(content(real), "new");
}

TEST_F(AtomicFileTest, AMissingDirectoryIsAnErrorNamingThePath) {
  const std::string path = dir_ + "/no-such-dir/out.svg";
  const std::string why = write_file_atomically(path, std::string("x"));
  EXPECT_NE(why.find(path + ": cannot create a temporary file beside it"), std::string::npos) << why;
}

TEST_F(AtomicFileTest, ADirectoryIsNotReplaced) {
  EXPECT_NE(write_file_atomically(dir_, std::string("x")).find("is a directory"), std::string::npos);
}

TEST_F(AtomicFileTest, AFullDeviceIsAnError) {
  const std::string why = write_file_atomically("/dev/full", std::string("x"));
  EXPECT_NE(why.find("/dev/full: cannot write"), std::string::npos) << why;
}

TEST_F(AtomicFileTest, ADeviceIsWrittenInPlace) {
  EXPECT_EQ(write_file_atomically("/dev/null", std::string("x")), "");
  struct stat st;
  ASSERT_EQ(stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));  // still the device
}

// A write that fails half way (here: the file size limit, which holds for root too) leaves the
// previous file as it was and removes the temporary.
TEST_F(AtomicFileTest, AFailedWriteLeavesThePreviousFileAndNoTemporary) {
  const std::string path = dir_ + "/keep.json";
  ASSERT_EQ(write_file_atomically(path, std::string("good")), "");
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    signal(SIGXFSZ, SIG_IGN);  // the write then fails with EFBIG instead of killing the child
    const rlimit limit = {16, 16};
    setrlimit(RLIMIT_FSIZE, &limit);
    const std::string why = write_file_atomically(path, std::string(4096, 'x'));
    _exit(why.find("cannot write: File too large") != std::string::npos ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  EXPECT_EQ(content(path), "good");
  EXPECT_EQ(entries(), std::vector<std::string>{"keep.json"});
}

// GIVEN a file opened early WHEN it is committed THEN the old content stays until the commit;
// WHEN it is abandoned THEN the temporary goes and the old file stays.
TEST_F(AtomicFileTest, AnOutputFileOpenedEarlyReplacesTheTargetOnlyAtCommit) {
  const std::string path = dir_ + "/out.json";
  ASSERT_EQ(write_file_atomically(path, std::string("old")), "");
  {
    AtomicOutputFile abandoned;
    ASSERT_EQ(abandoned.open(path), "");
    EXPECT_EQ(entries().size(), 2u);  // the target and its temporary
  }
  EXPECT_EQ(entries(), std::vector<std::string>{"out.json"});
  EXPECT_EQ(content(path), "old");
  AtomicOutputFile file;
  ASSERT_EQ(file.open(path), "");
  EXPECT_EQ(content(path), "old");
  ASSERT_EQ(file.commit(std::string("new")), "");
  EXPECT_EQ(content(path), "new");
  EXPECT_EQ(entries(), std::vector<std::string>{"out.json"});
  EXPECT_NE(file.commit(std::string("again")), "");  // once
  AtomicOutputFile missing;
  EXPECT_NE(missing.open(dir_ + "/no-such-dir/x").find("cannot create a temporary file beside it"),
            std::string::npos);
}

}  // namespace
}  // namespace xd::host
