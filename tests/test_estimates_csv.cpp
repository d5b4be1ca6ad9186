#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>

#include "csv_test_support.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/io/estimates_csv.hpp"

namespace imfphd {
namespace {

using testing_support::contains;

EstimateHistory read_text(const std::string& text, int K) {
  std::istringstream in(text);
  return read_estimates_csv(in, "est.csv", K);
}

ParseError parse_error_of(const std::string& text, int K) {
  return testing_support::expect_parse_error([&] { read_text(text, K); }, text);
}

TargetEstimate estimate(double px, double vx, double py, double vy, Label label, double w) {
  TargetEstimate e;
  e.x = Vector(4);
  e.x << px, vx, py, vy;
  e.label = label;
  e.w = w;
  return e;
}

EstimateHistory sample_estimates() {
  EstimateHistory history;
  history.scans.resize(3);
  history.scans[0] = {estimate(0.1, 1.0 / 3.0, -7e-310, 2, 0, 0.9999999999999999),
                      estimate(1e300, -0.0, 3, 4, kNoLabel, 1.0)};
  history.scans[2] = {estimate(-5, 6, 7, 8, 9007199254740993, 1e-12)};
  return history;
}

void expect_equal(const EstimateHistory& a, const EstimateHistory& b) {
  ASSERT_EQ(a.scan_count(), b.scan_count());
  for (int k = 1; k <= a.scan_count(); ++k) {
    ASSERT_EQ(a.at(k).size(), b.at(k).size()) << "k = " << k;
    for (std::size_t i = 0; i < a.at(k).size(); ++i) {
      EXPECT_EQ(a.at(k)[i].x, b.at(k)[i].x);
      EXPECT_EQ(a.at(k)[i].label, b.at(k)[i].label);
      EXPECT_EQ(a.at(k)[i].w, b.at(k)[i].w);
    }
  }
}

TEST(EstimatesCsv, WriteThenReadGivesTheSameEstimates) {
  const EstimateHistory history = sample_estimates();
  std::ostringstream out;
  write_estimates_csv(out, history);
  expect_equal(read_text(out.str(), 3), history);
}

TEST(EstimatesCsv, PathRoundTripThroughAtomicWrite) {
  const auto path =
      std::filesystem::temp_directory_path() / ("imfphd_est_" + std::to_string(::getpid()) + ".csv");
  write_estimates_csv(path, sample_estimates());
  expect_equal(read_estimates_csv(path, 3), sample_estimates());
  std::filesystem::remove(path);
}

TEST(EstimatesCsv, WritesDocumentedColumnsThenWeight) {
  EstimateHistory history;
  history.scans = {{estimate(1, 2, 3, 4, 5, 0.5)}};
  std::ostringstream out;
  write_estimates_csv(out, history);
  EXPECT_EQ(out.str(), "k,px,vx,py,vy,label,w\n1,1,2,3,4,5,0.5\n");
}

TEST(EstimatesCsv, OnlyKPxPyAreRequiredAndTheRestDefaults) {
  const EstimateHistory history = read_text("k,px,py\n2,1.5,-2.5\n", 2);
  ASSERT_EQ(history.scan_count(), 2);
  EXPECT_TRUE(history.at(1).empty());
  ASSERT_EQ(history.at(2).size(), 1u);
  const TargetEstimate& e = history.at(2)[0];
  EXPECT_EQ(e.x, (Vector(4) << 1.5, 0, -2.5, 0).finished());
  EXPECT_EQ(e.label, kNoLabel);
  EXPECT_EQ(e.w, 1.0);
}

TEST(EstimatesCsv, UnknownColumnsAreIgnoredAndOrderIsFree) {
  // Like a pandas export with an unnamed index column and a tool's own extras.
  const EstimateHistory history = read_text(
      "\xEF\xBB\xBF,score,py,label,k,px,note\r\n0,0.7,3,12,1,4,hello\r\n1,0.2,5,13,1,6,\r\n\r\n", 1);
  ASSERT_EQ(history.at(1).size(), 2u);
  EXPECT_EQ(history.at(1)[0].x, (Vector(4) << 4, 0, 3, 0).finished());
  EXPECT_EQ(history.at(1)[0].label, 12);
  EXPECT_EQ(history.at(1)[1].x, (Vector(4) << 6, 0, 5, 0).finished());
  EXPECT_EQ(history.at(1)[1].label, 13);
}

TEST(EstimatesCsv, MalformedInputNamesLineColumnAndProblem) {
  struct BadCase {
    std::string name, text;
    std::size_t line, column;
    std::string message;
  };
  const std::vector<BadCase> cases = {
      {"empty", "", 1, 1, "empty file: missing header"},
      {"missing py", "k,px,vx,label\n", 1, 1, "missing required column 'py'"},
      {"duplicate", "k,px,py,score,score\n", 1, 15, "duplicate column 'score'"},
      {"truncated", "k,px,py,label\n1,2,3\n", 2, 6, "expected 4 fields, found 3"},
      {"label not integer", "k,px,py,label\n1,2,3,1.5\n", 2, 7,
       "column 'label' must be an integer, found '1.5'"},
      {"w not number", "k,px,py,w\n1,2,3,heavy\n", 2, 7, "not a number in column 'w': 'heavy'"},
      {"vx inf", "k,px,vx,py\n1,2,-Inf,3\n", 2, 5, "NaN or infinity not allowed in column 'vx'"},
      {"px overflow", "k,px,py\n1,1e309,3\n", 2, 3, "out of the range of double in column 'px'"},
      {"k not integer", "k,px,py\n one ,1,1\n", 2, 2, "column 'k' must be an integer, found 'one'"},
      {"k out of range", "k,px,py\n-1,1,1\n", 2, 1, "k = -1 is outside 1..K"},
      {"unsorted", "k,px,py\n2,1,1\n2,1,1\n1,1,1\n", 4, 1, "k = 1 after k = 2"},
  };
  for (const auto& c : cases) {
    const ParseError e = parse_error_of(c.text, 3);
    EXPECT_EQ(e.where().file, "est.csv") << c.name;
    EXPECT_EQ(e.where().line, c.line) << c.name;
    EXPECT_EQ(e.where().column, c.column) << c.name;
    EXPECT_TRUE(contains(e.message(), c.message)) << c.name << ": " << e.what();
  }
}

TEST(EstimatesCsv, BadFieldInAnIgnoredColumnIsNotAnError) {
  const EstimateHistory history = read_text("k,px,py,comment\n1,1,2,n/a\n", 1);
  EXPECT_EQ(history.at(1).size(), 1u);
}

TEST(EstimatesCsv, WriterRejectsBadEstimatesBeforeWritingAnything) {
  EstimateHistory history = sample_estimates();
  history.scans[2][0].w = std::numeric_limits<double>::infinity();
  std::ostringstream out;
  EXPECT_THROW(write_estimates_csv(out, history), InvalidArgument);
  EXPECT_TRUE(out.str().empty());
  history = sample_estimates();
  history.scans[0][1].x = Vector::Zero(2);
  EXPECT_THROW(write_estimates_csv(out, history), InvalidArgument);
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
}  // namespace imfphd
