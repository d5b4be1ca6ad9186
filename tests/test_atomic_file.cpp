#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "imfphd/io/atomic_file.hpp"

namespace imfphd {
namespace {

namespace fs = std::filesystem;

// A fresh directory per test, removed afterwards, so leftover temporaries are visible.
class AtomicFile : public testing::Test {
 protected:
  void SetUp() override {
    const auto* info = testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("imfphd_atomic_" + std::to_string(::getpid()) + "_" + std::string(info->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<std::string> entries() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) names.push_back(entry.path().filename().string());
    return names;
  }

  static std::string content_of(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    return text.str();
  }

  fs::path dir_;
};

TEST_F(AtomicFile, CreatesFileWithExactContent) {
  const fs::path path = dir_ / "out.csv";
  write_file_atomically(path, [](std::ostream& out) { out << "a,b\n1,2\n"; });
  EXPECT_EQ(content_of(path), "a,b\n1,2\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"out.csv"});
}

TEST_F(AtomicFile, StringVariantReplacesPreviousContent) {
  const fs::path path = dir_ / "out.csv";
  write_file_atomically(path, std::string("old content that is longer\n"));
  write_file_atomically(path, std::string("new\n"));
  EXPECT_EQ(content_of(path), "new\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"out.csv"});
}

TEST_F(AtomicFile, ThrowingWriterLeavesOldFileIntactAndNoTemporary) {
  const fs::path path = dir_ / "out.csv";
  write_file_atomically(path, std::string("previous\n"));
  EXPECT_THROW(write_file_atomically(path,
                                     [](std::ostream& out) {
                                       out << "half written";
                                       out.flush();
                                       throw std::logic_error("writer failed");
                                     }),
               std::logic_error);
  EXPECT_EQ(content_of(path), "previous\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"out.csv"});
}

TEST_F(AtomicFile, ThrowingWriterCreatesNothingWhenNoFileExisted) {
  EXPECT_THROW(write_file_atomically(dir_ / "out.csv", [](std::ostream&) { throw std::runtime_error("no"); }),
               std::runtime_error);
  EXPECT_TRUE(entries().empty());
}

TEST_F(AtomicFile, FailedStreamIsReportedAndOldFileKept) {
  const fs::path path = dir_ / "out.csv";
  write_file_atomically(path, std::string("previous\n"));
  try {
    write_file_atomically(path, [](std::ostream& out) { out.setstate(std::ios::badbit); });
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_EQ(content_of(path), "previous\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"out.csv"});
}

TEST_F(AtomicFile, MissingFoldersAreCreatedAndRemovedAgainWhenTheWriteFails) {
  // As for a command's staged outputs: `track --out new/est.csv` makes new/, as `run --out` does.
  const fs::path path = dir_ / "new" / "deeper" / "out.csv";
  write_file_atomically(path, std::string("x\n"));
  EXPECT_EQ(content_of(path), "x\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"new"});

  const fs::path failing = dir_ / "other" / "deeper" / "out.csv";
  EXPECT_THROW(write_file_atomically(failing, [](std::ostream&) { throw std::runtime_error("no"); }),
               std::runtime_error);
  EXPECT_FALSE(fs::exists(dir_ / "other"));
  EXPECT_EQ(entries(), std::vector<std::string>{"new"});
}

TEST_F(AtomicFile, DirectoryAtThePathIsAnError) {
  fs::create_directory(dir_ / "sub");
  EXPECT_THROW(write_file_atomically(dir_ / "sub", std::string("x")), std::runtime_error);
  EXPECT_TRUE(fs::is_directory(dir_ / "sub"));
}

TEST_F(AtomicFile, ReplacedFileKeepsItsPermissions) {
  const fs::path path = dir_ / "out.csv";
  write_file_atomically(path, std::string("one"));
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  write_file_atomically(path, std::string("two"));
  struct stat info {};
  ASSERT_EQ(::stat(path.c_str(), &info), 0);
  EXPECT_EQ(info.st_mode & 07777, 0640u);
  EXPECT_EQ(content_of(path), "two");
}

TEST_F(AtomicFile, RelativePathWritesIntoTheCurrentDirectory) {
  const fs::path previous = fs::current_path();
  fs::current_path(dir_);
  write_file_atomically("rel.csv", std::string("r\n"));
  fs::current_path(previous);
  EXPECT_EQ(content_of(dir_ / "rel.csv"), "r\n");
  EXPECT_EQ(entries(), std::vector<std::string>{"rel.csv"});
}

TEST_F(AtomicFile, StagedFilesReplaceTheirTargetsOnlyOnCommit) {
  write_file_atomically(dir_ / "a.csv", std::string("old a\n"));
  {
    StagedFiles files;
    files.stage(dir_ / "a.csv", std::string("new a\n"));
    files.stage(dir_ / "sub" / "deeper" / "b.csv", [](std::ostream& out) { out << "new b\n"; });
    EXPECT_EQ(content_of(dir_ / "a.csv"), "old a\n");
    EXPECT_FALSE(fs::exists(dir_ / "sub" / "deeper" / "b.csv"));
    EXPECT_EQ(files.targets(), (std::vector<fs::path>{dir_ / "a.csv", dir_ / "sub" / "deeper" / "b.csv"}));
    files.commit();
    EXPECT_TRUE(files.targets().empty());
  }
  EXPECT_EQ(content_of(dir_ / "a.csv"), "new a\n");
  EXPECT_EQ(content_of(dir_ / "sub" / "deeper" / "b.csv"), "new b\n");
  EXPECT_EQ(entries(), (std::vector<std::string>{"a.csv", "sub"})) << "no temporary left";
}

TEST_F(AtomicFile, StagedFilesLeaveEverythingAsItWasWhenOneTargetFails) {
  write_file_atomically(dir_ / "truth.csv", std::string("OLD\n"));
  fs::create_directory(dir_ / "meas.csv");
  {
    StagedFiles files;
    files.stage(dir_ / "truth.csv", std::string("new\n"));
    files.stage(dir_ / "new" / "folder" / "x.csv", std::string("x\n"));
    try {
      files.stage(dir_ / "meas.csv", std::string("new\n"));
      FAIL() << "expected std::runtime_error";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find((dir_ / "meas.csv").string() + ": it is a directory"),
                std::string::npos)
          << e.what();
    }
    EXPECT_THROW(files.stage(dir_ / "truth.csv", std::string("twice\n")), std::runtime_error);
    EXPECT_THROW(files.stage(dir_ / "y.csv", [](std::ostream&) { throw std::logic_error("writer failed"); }),
                 std::logic_error);
  }  // destroyed without commit()
  EXPECT_EQ(content_of(dir_ / "truth.csv"), "OLD\n");
  EXPECT_TRUE(fs::is_directory(dir_ / "meas.csv"));
  // No temporary, and the folders the set created are gone.
  auto names = entries();
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"meas.csv", "truth.csv"}));
}

TEST_F(AtomicFile, StagedFilesCommitNothingWhenATargetBecameADirectory) {
  write_file_atomically(dir_ / "a.csv", std::string("old a\n"));
  {
    StagedFiles files;
    files.stage(dir_ / "a.csv", std::string("new a\n"));
    files.stage(dir_ / "b.csv", std::string("new b\n"));
    fs::create_directory(dir_ / "b.csv");
    EXPECT_THROW(files.commit(), std::runtime_error);
  }
  EXPECT_EQ(content_of(dir_ / "a.csv"), "old a\n");
  auto names = entries();
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a.csv", "b.csv"}));
}

TEST_F(AtomicFile, OutputChecksRejectFoldersFilesAsFoldersAndDevices) {
  fs::create_directory(dir_ / "sub");
  write_file_atomically(dir_ / "plain", std::string("x"));
  EXPECT_NO_THROW(check_output_file(dir_ / "new.csv"));
  EXPECT_NO_THROW(check_output_file(dir_ / "missing" / "deeper" / "new.csv"));
  EXPECT_NO_THROW(check_output_file(dir_ / "plain"));
  EXPECT_THROW(check_output_file(dir_ / "sub"), std::runtime_error);
  EXPECT_THROW(check_output_file(""), std::runtime_error);
  try {
    check_output_file(dir_ / "plain" / "deeper" / "x.csv");
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find((dir_ / "plain").string() + " is not a directory"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "missing"));
  // Renaming over a device (say --out /dev/null) would replace the device with a plain file. A
  // FIFO of our own stands for it (creating a device needs root).
  const fs::path fifo = dir_ / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_THROW(check_output_file(fifo), std::runtime_error);
  EXPECT_THROW(write_file_atomically(fifo, std::string("x")), std::runtime_error);
  struct stat info {};
  ASSERT_EQ(::lstat(fifo.c_str(), &info), 0);
  EXPECT_TRUE(S_ISFIFO(info.st_mode));
}

// The checks find what would only fail when writing: a name longer than the file system allows,
// and a folder no file can be created in, which access() cannot tell for root (/proc). They
// probe by creating a file and leave nothing behind.
TEST_F(AtomicFile, OutputChecksRejectOverlongNamesAndFoldersThatTakeNoFilesAndLeaveNothing) {
  const std::string long_name(300, 'a');
  for (const fs::path& path : {dir_ / long_name, dir_ / long_name / "x.csv"}) {
    try {
      check_output_file(path);
      FAIL() << "expected std::runtime_error for " << path;
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("File name too long"), std::string::npos) << e.what();
    }
  }
  if (fs::is_directory("/proc/self")) {
    EXPECT_THROW(check_output_file("/proc/self/imfphd-out/x.csv"), std::runtime_error);
  }
  EXPECT_NO_THROW(check_output_file(dir_ / "new.csv"));
  EXPECT_NO_THROW(check_output_file(dir_ / "missing" / "new.csv"));
  EXPECT_TRUE(entries().empty()) << entries().front();
}

}  // namespace
}  // namespace imfphd
