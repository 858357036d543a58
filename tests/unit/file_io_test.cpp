// StagedOutput: an output is in place only once committed, and one never committed leaves the
// destination and its folder as they were.
#include <gtest/gtest.h>

#include <dirent.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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

// commitAll: a group of outputs is put in place all or nothing.

TEST_F(StagedOutputTest, CommitAllPutsEveryOutputInPlaceAndLeavesNothingElse) {
  ASSERT_TRUE(writeOutput(path("a"), "old a", 5));
  ASSERT_TRUE(writeOutput(path("b"), "old b", 5));
  std::vector<StagedOutput> group;
  for (const char* name : {"a", "b", "c"}) {
    Result<StagedOutput> st = StagedOutput::stage(path(name), name, 1);
    ASSERT_TRUE(st) << st.status().message();
    group.push_back(std::move(*st));
  }
  ASSERT_TRUE(StagedOutput::commitAll(group));
  EXPECT_EQ(contents(path("a")), "a");
  EXPECT_EQ(contents(path("b")), "b");
  EXPECT_EQ(contents(path("c")), "c");
  std::vector<std::string> left = files();
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"a", "b", "c"}));  // no temporary, no kept copy
  EXPECT_EQ(StagedOutput::commitAll(group).code(), ErrorCode::kInternal);  // committed already
}

TEST_F(StagedOutputTest, CommitAllTakesBackEveryRenameWhenTheSecondOfThreeFails) {
  ASSERT_TRUE(writeOutput(path("first"), "old first", 9));
  ASSERT_EQ(::symlink("first", path("link").c_str()), 0);  // a link's file is what is replaced
  std::vector<StagedOutput> group;
  for (const char* name : {"link", "second", "third"}) {
    Result<StagedOutput> st = StagedOutput::stage(path(name), "new", 3);
    ASSERT_TRUE(st) << st.status().message();
    group.push_back(std::move(*st));
  }
  // The second destination turns into a folder that is not empty: its rename fails (EISDIR).
  ASSERT_EQ(::mkdir(path("second").c_str(), 0755), 0);
  ASSERT_TRUE(writeOutput(path("second/inside"), "x", 1));
  size_t failed = 99;
  Status s = StagedOutput::commitAll(group, &failed);
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_EQ(s.message(), "is a directory");
  EXPECT_EQ(failed, 1u);
  EXPECT_EQ(contents(path("first")), "old first");  // put back
  struct stat st;
  ASSERT_EQ(::lstat(path("link").c_str(), &st), 0);
  EXPECT_TRUE(S_ISLNK(st.st_mode));
  EXPECT_EQ(contents(path("second/inside")), "x");
  EXPECT_NE(::lstat(path("third").c_str(), &st), 0);  // never renamed, or removed again
  std::vector<std::string> left = files();
  std::sort(left.begin(), left.end());
  EXPECT_EQ(left, (std::vector<std::string>{"first", "link", "second"}));
  ::unlink(path("second/inside").c_str());
  ::rmdir(path("second").c_str());
}

TEST_F(StagedOutputTest, CommitAllRemovesTheNewFilesWhenALaterRenameFails) {
  ASSERT_TRUE(writeOutput(path("old"), "old", 3));
  std::vector<StagedOutput> group;
  for (const char* name : {"new1", "old", "gone", "new2"}) {
    Result<StagedOutput> st = StagedOutput::stage(path(name), "new", 3);
    ASSERT_TRUE(st) << st.status().message();
    group.push_back(std::move(*st));
  }
  // The third output's temporary file vanishes: its rename fails (ENOENT) after two were done.
  for (const std::string& f : files())
    if (f.rfind(".gone.tmp.", 0) == 0) {
      ASSERT_EQ(::unlink(path(f).c_str()), 0);
    }
  size_t failed = 99;
  Status s = StagedOutput::commitAll(group, &failed);
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_EQ(s.message(), "no such file or directory");
  EXPECT_EQ(failed, 2u);
  EXPECT_EQ(contents(path("old")), "old");
  EXPECT_EQ(files(), std::vector<std::string>{"old"});
}

TEST_F(StagedOutputTest, CommitAllWritesADeviceBeforeAnyRename) {
  ASSERT_TRUE(writeOutput(path("a"), "old a", 5));
  std::vector<StagedOutput> group;
  for (std::string name : {path("a"), std::string("/dev/full"), path("c")}) {
    Result<StagedOutput> st = StagedOutput::stage(name, "new", 3);
    ASSERT_TRUE(st) << st.status().message();
    group.push_back(std::move(*st));
  }
  size_t failed = 99;
  Status s = StagedOutput::commitAll(group, &failed);
  EXPECT_EQ(s.code(), ErrorCode::kIo);
  EXPECT_EQ(s.message(), "no space left on device");
  EXPECT_EQ(failed, 1u);
  EXPECT_EQ(contents(path("a")), "old a");
  EXPECT_EQ(files(), std::vector<std::string>{"a"});
  struct stat st;
  ASSERT_EQ(::stat("/dev/full", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
}

}  // namespace
