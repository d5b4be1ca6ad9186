#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "csv_test_support.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/io/truth_csv.hpp"

namespace imfphd {
namespace {

using testing_support::contains;

Truth read_text(const std::string& text, int K) {
  std::istringstream in(text);
  return read_truth_csv(in, "truth.csv", K);
}

ParseError parse_error_of(const std::string& text, int K) {
  return testing_support::expect_parse_error([&] { read_text(text, K); }, text);
}

TargetState target(int id, double px, double vx, double py, double vy) {
  TargetState t;
  t.id = id;
  t.x = Vector(4);
  t.x << px, vx, py, vy;
  return t;
}

Truth sample_truth() {
  Truth truth;
  truth.scans.resize(5);
  truth.scans[0] = {target(1, 0.1, 1.0 / 3.0, -2e-7, 5e-324)};
  truth.scans[1] = {target(1, 1e300, -0.0, 3, 4), target(7, -1.5, 2.25, 1e-300, -123456.789)};
  // scans 3 and 5 are empty
  truth.scans[3] = {target(2, 0, 0, 0, 0)};
  return truth;
}

void expect_equal(const Truth& a, const Truth& b) {
  ASSERT_EQ(a.scan_count(), b.scan_count());
  for (int k = 1; k <= a.scan_count(); ++k) {
    ASSERT_EQ(a.at(k).size(), b.at(k).size()) << "k = " << k;
    for (std::size_t i = 0; i < a.at(k).size(); ++i) {
      EXPECT_EQ(a.at(k)[i].id, b.at(k)[i].id);
      EXPECT_EQ(a.at(k)[i].x, b.at(k)[i].x) << "k = " << k;  // exact: shortest round-trip text
    }
  }
}

const std::string kHeader = "k,id,px,vx,py,vy\n";

TEST(TruthCsv, WriteThenReadGivesTheSameTruth) {
  const Truth truth = sample_truth();
  std::ostringstream out;
  write_truth_csv(out, truth);
  EXPECT_EQ(out.str().substr(0, kHeader.size()), kHeader);
  expect_equal(read_text(out.str(), 5), truth);
}

TEST(TruthCsv, PathRoundTripThroughAtomicWrite) {
  const auto path =
      std::filesystem::temp_directory_path() / ("imfphd_truth_" + std::to_string(::getpid()) + ".csv");
  write_truth_csv(path, sample_truth());
  expect_equal(read_truth_csv(path, 5), sample_truth());
  std::filesystem::remove(path);
}

TEST(TruthCsv, WritesTheDocumentedColumnOrder) {
  Truth truth;
  truth.scans = {{target(3, 1, 2, 3, 4)}};
  std::ostringstream out;
  write_truth_csv(out, truth);
  EXPECT_EQ(out.str(), "k,id,px,vx,py,vy\n1,3,1,2,3,4\n");
}

TEST(TruthCsv, ReadsColumnsInAnyOrderWithBomCrlfSpacesAndTrailingBlankLines) {
  const Truth truth = read_text("\xEF\xBB\xBFvy, py ,vx,px,id,k\r\n 4 ,3,2,1,9, 2\r\n\r\n\n", 3);
  ASSERT_EQ(truth.scan_count(), 3);
  EXPECT_TRUE(truth.at(1).empty());
  ASSERT_EQ(truth.at(2).size(), 1u);
  EXPECT_EQ(truth.at(2)[0].id, 9);
  EXPECT_EQ(truth.at(2)[0].x, (Vector(4) << 1, 2, 3, 4).finished());
  EXPECT_TRUE(truth.at(3).empty());
}

TEST(TruthCsv, HeaderOnlyGivesKEmptyScans) {
  const Truth truth = read_text(kHeader, 4);
  EXPECT_EQ(truth.scan_count(), 4);
  for (int k = 1; k <= 4; ++k) EXPECT_TRUE(truth.at(k).empty());
}

struct BadCase {
  std::string name;
  std::string text;
  std::size_t line;
  std::size_t column;
  std::string message;
};

TEST(TruthCsv, MalformedInputNamesLineColumnAndProblem) {
  const std::vector<BadCase> cases = {
      {"empty", "", 1, 1, "empty file: missing header"},
      {"missing column", "k,id,px,vx,py\n", 1, 1, "missing required column 'vy'"},
      {"extra column", "k,id,px,vx,py,vy,w\n", 1, 18, "unexpected column 'w'"},
      {"duplicate column", "k,id,px,vx,py,px\n", 1, 15, "duplicate column 'px'"},
      {"truncated", kHeader + "1,1,0,0,0,0\n1,2,0,0\n", 3, 8, "expected 6 fields, found 4"},
      {"too many fields", kHeader + "1,1,0,0,0,0,5\n", 2, 13, "expected 6 fields, found 7"},
      {"non-numeric", kHeader + "1,1,0,0,0,0\n1,2,abc,0,0,0\n", 3, 5, "not a number in column 'px': 'abc'"},
      {"nan", kHeader + "1,1,0,nan,0,0\n", 2, 7, "NaN or infinity not allowed in column 'vx'"},
      {"inf", kHeader + "1,1,0,0,0,inf\n", 2, 11, "NaN or infinity not allowed in column 'vy'"},
      {"overflow", kHeader + "1,1,0,0,1e400,0\n", 2, 9, "out of the range of double in column 'py': '1e400'"},
      {"k not integer", kHeader + "1.5,1,0,0,0,0\n", 2, 1, "column 'k' must be an integer, found '1.5'"},
      {"k zero", kHeader + "0,1,0,0,0,0\n", 2, 1, "k = 0 is outside 1..K (K = 3 scans)"},
      {"k too large", kHeader + "4,1,0,0,0,0\n", 2, 1, "k = 4 is outside 1..K"},
      {"k decreasing", kHeader + "2,1,0,0,0,0\n1,1,0,0,0,0\n", 3, 1,
       "k = 1 after k = 2: rows must be sorted"},
      {"id not integer", kHeader + "1,x1,0,0,0,0\n", 2, 3, "column 'id' must be an integer, found 'x1'"},
      {"id overflow", kHeader + "1,99999999999,0,0,0,0\n", 2, 3, "target id 99999999999 out of range"},
      {"duplicate id", kHeader + "1,4,0,0,0,0\n1,5,0,0,0,0\n1,4,1,1,1,1\n", 4, 3,
       "duplicate target id 4 in scan k = 1 (first at line 2)"},
  };
  for (const auto& c : cases) {
    const ParseError e = parse_error_of(c.text, 3);
    EXPECT_EQ(e.where().file, "truth.csv") << c.name;
    EXPECT_EQ(e.where().line, c.line) << c.name;
    EXPECT_EQ(e.where().column, c.column) << c.name;
    EXPECT_TRUE(contains(e.message(), c.message)) << c.name;
    EXPECT_TRUE(contains(e.what(), "truth.csv:" + std::to_string(c.line) + ":")) << c.name;
  }
}

TEST(TruthCsv, SameIdInDifferentScansIsFine) {
  const Truth truth = read_text(kHeader + "1,4,0,0,0,0\n2,4,1,0,0,0\n", 2);
  EXPECT_EQ(truth.at(1).size(), 1u);
  EXPECT_EQ(truth.at(2).size(), 1u);
}

TEST(TruthCsv, MissingFileIsAnErrorNamingIt) {
  try {
    read_truth_csv(std::filesystem::path("/nonexistent/dir/truth.csv"), 3);
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_TRUE(contains(e.what(), "/nonexistent/dir/truth.csv"));
  }
}

TEST(TruthCsv, WriterRejectsBadStatesBeforeWritingAnything) {
  Truth truth = sample_truth();
  truth.scans[3][0].x = Vector::Zero(3);
  std::ostringstream out;
  EXPECT_THROW(write_truth_csv(out, truth), InvalidArgument);
  EXPECT_TRUE(out.str().empty());
  truth = sample_truth();
  truth.scans[1][1].x(2) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(write_truth_csv(out, truth), InvalidArgument);
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
}  // namespace imfphd
