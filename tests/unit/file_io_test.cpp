// StagedOutput: an output is in place only once committed, and one never committed leaves the
// destination and its folder as they were.
#include <gtest/gtest.h>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "morphpack/formats/file_io.h"

using namespace morphpack;

namespace {

class StagedOutputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/morphpack-staged-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    for (const std::string& f : files()) ::unlink((dir_ + "/" + f).c_str());
    ::rmdir(dir_.c_str());
  }
  std::string path(const std::string& name) const { return dir_ + "/" + name; }
  /// The folder's entries, hidden ones (the temporary files) included.
  std::vector<std::string> files() const {
    std::vector<std::string> out;
    if (DIR* d = ::opendir(dir_.c_str())) {
      while (dirent* e = ::readdir(d))
        if (std::string(e->d_name) != "." && std::string(e->d_name) != "..") out.push_back(e->d_name);
      ::closedir(d);
    }
    return out;
  }
  static std::string contents(const std::string& p) {
    Result<std::vector<uint8_t>> bytes = readInput(p);
    return bytes ? std::string(bytes->begin(), bytes->end()) : "<unreadable>";
  }
  std::string dir_;
};

TEST_F(StagedOutputTest, CommitReplacesTheFileAndLeavesNoTemporary) {
  ASSERT_TRUE(writeOutput(path("out"), "old", 3));
  const std::string data = "new bytes";
  Result<StagedOutput> staged = StagedOutput::stage(path("out"), data.data(), data.size());
  ASSERT_TRUE(staged) << staged.status().message();
  EXPECT_EQ(contents(path("out")), "old");  // staged, not yet in place
  EXPECT_EQ(files().size(), 2u);            // the output and its temporary file
  ASSERT_TRUE(staged->commit());
  EXPECT_EQ(contents(path("out")), "new bytes");
  EXPECT_EQ(files(), std::vector<std::string>{"out"});
  Status again = staged->commit();
  EXPECT_EQ(again.code(), ErrorCode::kInternal);
}

TEST_F(StagedOutputTest, AnOutputNeverCommittedLeavesEverythingAsItWas) {
  ASSERT_TRUE(writeOutput(path("kept"), "old", 3));
  {
    Result<StagedOutput> a = StagedOutput::stage(path("kept"), "abc", 3);
    Result<StagedOutput> b = StagedOutput::stage(path("new"), "def", 3);
    ASSERT_TRUE(a && b);
    StagedOutput moved = std::move(*b);  // the moved-from one owns nothing any more
    EXPECT_EQ(b->commit().code(), ErrorCode::kInternal);
  }
  EXPECT_EQ(contents(path("kept")), "old");
  EXPECT_EQ(files(), std::vector<std::string>{"kept"});
}

TEST_F(StagedOutputTest, AFolderThatIsNotThereFailsAtStage) {
  Result<StagedOutput> staged = StagedOutput::stage(path("no/such/out"), "x", 1);
  ASSERT_FALSE(staged);
  EXPECT_EQ(staged.status().code(), ErrorCode::kIo);
  EXPECT_EQ(staged.status().message(), "no such file or directory");
  Result<StagedOutput> folder = StagedOutput::stage(dir_, "x", 1);
  ASSERT_FALSE(folder);
  EXPECT_EQ(folder.status().message(), "is a directory");
  EXPECT_TRUE(files().empty());
}

TEST_F(StagedOutputTest, ADeviceIsWrittenIntoAtCommit) {
  Result<StagedOutput> full = StagedOutput::stage("/dev/full", "x", 1);
  ASSERT_TRUE(full) << full.status().message();  // nothing is written before commit()
  Status s = full->commit();
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_EQ(s.message(), "no space left on device");
  struct stat st;
  ASSERT_EQ(::stat("/dev/full", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));  // written into, never replaced by a file
}

}  // namespace
