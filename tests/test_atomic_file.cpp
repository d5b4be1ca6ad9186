#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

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

TEST_F(AtomicFile, MissingDirectoryIsAnErrorNamingThePath) {
  const fs::path path = dir_ / "no_such_dir" / "out.csv";
  try {
    write_file_atomically(path, std::string("x"));
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir_ / "no_such_dir"));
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

}  // namespace
}  // namespace imfphd
