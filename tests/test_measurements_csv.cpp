#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <sstream>

#include "csv_test_support.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/io/measurements_csv.hpp"

namespace imfphd {
namespace {

using testing_support::contains;

MeasurementHistory read_text(const std::string& text, int K) {
  std::istringstream in(text);
  return read_measurements_csv(in, "meas.csv", K);
}

ParseError parse_error_of(const std::string& text, int K) {
  return testing_support::expect_parse_error([&] { read_text(text, K); }, text);
}

MeasurementHistory sample_measurements() {
  MeasurementHistory history;
  history.scans.resize(4);
  history.scans[0] = (Matrix(2, 3) << 0.1, -1e-300, 1e300, 1.0 / 3.0, 5e-324, -0.0).finished();
  history.scans[1] = Matrix(2, 0);
  history.scans[2] = (Matrix(2, 1) << -250.125, 999.5).finished();
  history.scans[3] = Matrix(2, 0);
  return history;
}

void expect_equal(const MeasurementHistory& a, const MeasurementHistory& b) {
  ASSERT_EQ(a.scan_count(), b.scan_count());
  for (int k = 1; k <= a.scan_count(); ++k) {
    ASSERT_EQ(a.at(k).rows(), 2) << "k = " << k;
    ASSERT_EQ(a.at(k).cols(), b.at(k).cols()) << "k = " << k;
    EXPECT_EQ(a.at(k), b.at(k)) << "k = " << k;
  }
}

TEST(MeasurementsCsv, WriteThenReadGivesTheSameMeasurements) {
  const MeasurementHistory history = sample_measurements();
  std::ostringstream out;
  write_measurements_csv(out, history);
  expect_equal(read_text(out.str(), 4), history);
}

TEST(MeasurementsCsv, PathRoundTripThroughAtomicWrite) {
  const auto path =
      std::filesystem::temp_directory_path() / ("imfphd_meas_" + std::to_string(::getpid()) + ".csv");
  write_measurements_csv(path, sample_measurements());
  expect_equal(read_measurements_csv(path, 4), sample_measurements());
  std::filesystem::remove(path);
}

TEST(MeasurementsCsv, WritesOneRowPerMeasurementInColumnOrder) {
  MeasurementHistory history;
  history.scans = {Matrix(0, 0), (Matrix(2, 2) << 1, 2, 3, 4).finished()};
  std::ostringstream out;
  write_measurements_csv(out, history);
  EXPECT_EQ(out.str(), "k,x,y\n2,1,3\n2,2,4\n");
}

TEST(MeasurementsCsv, ScansWithoutRowsAreEmptyTwoRowSets) {
  const MeasurementHistory history = read_text("k,x,y\n2,1,2\n", 3);
  ASSERT_EQ(history.scan_count(), 3);
  EXPECT_EQ(history.at(1).rows(), 2);
  EXPECT_EQ(history.at(1).cols(), 0);
  EXPECT_EQ(history.at(2), (Matrix(2, 1) << 1, 2).finished());
  EXPECT_EQ(history.at(3).rows(), 2);
  EXPECT_EQ(history.at(3).cols(), 0);
}

TEST(MeasurementsCsv, ReadsColumnsInAnyOrderWithBomAndCrlf) {
  const MeasurementHistory history = read_text("\xEF\xBB\xBFy ,k, x\r\n2,1,1\r\n4,1,3\r\n\r\n", 1);
  EXPECT_EQ(history.at(1), (Matrix(2, 2) << 1, 3, 2, 4).finished());
}

TEST(MeasurementsCsv, ReadsAFileWhoseFieldsAreAllQuoted) {
  // pandas' to_csv(quoting=csv.QUOTE_ALL) and spreadsheet exports write this.
  const MeasurementHistory history = read_text("\"k\",\"x\",\"y\"\n\"1\",\"1\",\"2\"\n1,3,\"4\"\n", 1);
  EXPECT_EQ(history.at(1), (Matrix(2, 2) << 1, 3, 2, 4).finished());
}

TEST(MeasurementsCsv, MalformedInputNamesLineColumnAndProblem) {
  struct BadCase {
    std::string name, text;
    std::size_t line, column;
    std::string message;
  };
  const std::vector<BadCase> cases = {
      {"empty", "\n", 1, 1, "empty file: missing header"},
      {"missing y", "k,x\n", 1, 1, "missing required column 'y'"},
      {"extra column", "k,x,y,snr\n", 1, 7, "unexpected column 'snr'"},
      {"duplicate", "k,x,y,k\n", 1, 7, "duplicate column 'k'"},
      {"truncated", "k,x,y\n1,2\n", 2, 4, "expected 3 fields, found 2"},
      {"non-numeric", "k,x,y\n1,2,3\n1,2, 3;4\n", 3, 6, "not a number in column 'y': '3;4'"},
      {"decimal comma", "k,x,y\n1,2,3\n1,2,3,5\n", 3, 7, "expected 3 fields, found 4"},
      {"nan", "k,x,y\n1,NaN,3\n", 2, 3, "NaN or infinity not allowed in column 'x'"},
      {"overflow", "k,x,y\n1,-1e999,3\n", 2, 3, "out of the range of double"},
      {"k out of range", "k,x,y\n6,1,1\n", 2, 1, "k = 6 is outside 1..K (K = 5 scans)"},
      {"unsorted", "k,x,y\n3,1,1\n2,1,1\n", 3, 1, "k = 2 after k = 3"},
  };
  for (const auto& c : cases) {
    const ParseError e = parse_error_of(c.text, 5);
    EXPECT_EQ(e.where().file, "meas.csv") << c.name;
    EXPECT_EQ(e.where().line, c.line) << c.name;
    EXPECT_EQ(e.where().column, c.column) << c.name;
    EXPECT_TRUE(contains(e.message(), c.message)) << c.name << ": " << e.what();
  }
}

TEST(MeasurementsCsv, WriterRejectsWrongShapeBeforeWritingAnything) {
  MeasurementHistory history = sample_measurements();
  history.scans[2] = Matrix::Zero(3, 1);
  std::ostringstream out;
  EXPECT_THROW(write_measurements_csv(out, history), InvalidArgument);
  EXPECT_TRUE(out.str().empty());
}

}  // namespace
}  // namespace imfphd
