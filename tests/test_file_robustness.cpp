// File readers on hostile input, at the library level, for what tests/test_*_csv.cpp do not cover:
// the noise-sample reader, NUL bytes, lone carriage returns, a byte order mark that is not at the
// start, unreadable streams, a sparse 1 GiB file. And the replay of every input the fuzzers keep
// (tests/data/regressions/<target>/ and the seed corpora fuzz/corpus/<target>/) through the same
// bodies the fuzz targets run, so a fixed crash stays fixed in the default suite.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#define IMFPHD_FUZZ_THROW 1
#include "../fuzz/fuzz_targets.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/io/csv.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/io/samples_csv.hpp"
#include "imfphd/io/truth_csv.hpp"

namespace imfphd {
namespace {

namespace fs = std::filesystem;

const fs::path kDataDir = IMFPHD_TEST_DATA_DIR;
const fs::path kSourceDir = kDataDir.parent_path().parent_path();

// The ParseError `read` throws, or a failure naming what it returned instead.
template <typename Read>
ParseError parse_error_of(Read read) {
  try {
    read();
  } catch (const ParseError& e) {
    return e;
  }
  ADD_FAILURE() << "no ParseError";
  return ParseError({}, "none");
}

Matrix samples(const std::string& text) {
  std::istringstream in(text);
  return read_samples_csv(in, "s.csv");
}

TEST(FileRobustness, SamplesReadWithOrWithoutHeaderBomAndCrlf) {
  const Matrix a = samples("x,y\n1,2\n3,4\n");
  const Matrix b = samples(
      "\xEF\xBB\xBF"
      "1,2\r\n\r\n 3 , +4 \r\n");
  ASSERT_EQ(a.rows(), 2);
  ASSERT_EQ(a.cols(), 2);
  EXPECT_EQ(a, b);
  EXPECT_EQ(a(1, 1), 4.0);
  const Matrix one = samples("r\n-0.5\n");
  ASSERT_EQ(one.cols(), 1);
  EXPECT_EQ(one(0, 0), -0.5);
  // Names that begin with a sign, a point or a letter are a header; so are nan- and inf-free words.
  EXPECT_EQ(samples("-x,.y\n1,2\n").rows(), 1);
  EXPECT_EQ(samples("dx [m],dy [m]\n1,2\n").rows(), 1);
  EXPECT_EQ(samples("index,information\n1,2\n").rows(), 1);
  EXPECT_EQ(samples(" 1 , 2\n3,4\n").rows(), 2);  // spaced numbers are a sample
}

TEST(FileRobustness, MalformedSamplesNameLineAndColumn) {
  struct Case {
    std::string text;
    std::size_t line, column;
    std::string message;
  };
  const Case cases[] = {
      {"", 1, 1, "no samples"},
      {"x,y\n", 2, 1, "no samples"},
      {"x,y\n1,2\n1,2,3\n", 3, 5, "expected 2 fields, found 3"},
      {"x,y\n1,2\n1\n", 3, 2, "expected 2 fields, found 1"},
      {"1,2\n1,inf\n", 2, 3, "NaN or infinity"},
      {"1,2\n1,\n", 2, 3, "empty value"},
      {"1,2\n1,2e\n", 2, 3, "not a number"},
      {"1,2\n-1e400,2\n", 2, 1, "out of the range of double"},
      // Only the first row may be a header: a second non-numeric row is an error.
      {"x,y\nx,y\n", 2, 1, "not a number"},
      // A first row that holds a number is a sample, not a header: its bad field is an error
      // (these were taken for a header, and the sample dropped without a word).
      {"1,2x\n3,4\n", 1, 3, "not a number"},
      {"1st,2nd\n3,4\n", 1, 1, "read as a sample, not a header"},
      {"1e400,2\n3,4\n", 1, 1, "out of the range of double"},
      {"0x10,2\n3,4\n", 1, 1, "not a number"},
      {"x,-.5\n3,4\n", 1, 1, "not a number"},
      {"NaN,2\n3,4\n", 1, 1, "NaN or infinity"},
      {"-Inf,2\n3,4\n", 1, 1, "NaN or infinity"},
  };
  for (const auto& c : cases) {
    const ParseError e = parse_error_of([&] { samples(c.text); });
    EXPECT_EQ(e.where().file, "s.csv");
    EXPECT_EQ(e.where().line, c.line) << c.text << ": " << e.what();
    EXPECT_EQ(e.where().column, c.column) << c.text << ": " << e.what();
    EXPECT_NE(e.message().find(c.message), std::string::npos) << c.text << ": " << e.what();
  }
}

MeasurementHistory measurements(const std::string& text, int K = 5) {
  std::istringstream in(text);
  return read_measurements_csv(in, "m.csv", K);
}

TEST(FileRobustness, NulBytesAndLoneCarriageReturnsAreErrorsAtTheirPosition) {
  const ParseError nul = parse_error_of([] { measurements(std::string("k,x,y\n1,2,3\n1,2\0,3\n", 20)); });
  EXPECT_EQ(nul.where().line, 3u) << nul.what();
  EXPECT_EQ(nul.where().column, 3u) << nul.what();
  // Old Mac line ends: the whole file is one line, whose header is not k,x,y.
  const ParseError cr = parse_error_of([] { measurements("k,x,y\r1,2,3\r"); });
  EXPECT_EQ(cr.where().line, 1u) << cr.what();
  EXPECT_GE(cr.where().column, 1u) << cr.what();
}

TEST(FileRobustness, ByteOrderMarkAfterTheStartIsNotSkipped) {
  const ParseError e = parse_error_of([] {
    measurements(
        "k,x,y\n\xEF\xBB\xBF"
        "1,2,3\n");
  });
  EXPECT_EQ(e.where().line, 2u);
  EXPECT_EQ(e.where().column, 1u);
  const ParseError only = parse_error_of([] { measurements("\xEF\xBB\xBF"); });
  EXPECT_NE(only.message().find("empty file"), std::string::npos) << only.what();
}

TEST(FileRobustness, SubnormalAndSignedZeroNumbersReadExactly) {
  const MeasurementHistory h = measurements("k,x,y\n1,4.9e-324,-0.0\n2,-1.7976931348623157e308,1e-310\n");
  EXPECT_EQ(h.at(1)(0, 0), std::numeric_limits<double>::denorm_min());
  EXPECT_TRUE(std::signbit(h.at(1)(1, 0)));
  EXPECT_EQ(h.at(2)(0, 0), std::numeric_limits<double>::lowest());
  EXPECT_EQ(h.at(2)(1, 0), 1e-310);
}

TEST(FileRobustness, DirectoryOrFailingStreamIsARuntimeErrorNotAParseError) {
  const auto dir = fs::temp_directory_path() / ("imfphd-robust-dir-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  bool runtime = false;
  try {
    read_truth_csv(dir, 3);
  } catch (const ParseError& e) {
    ADD_FAILURE() << "a directory is not a malformed file: " << e.what();
  } catch (const std::runtime_error& e) {
    runtime = true;
    // Regression: libstdc++'s std::ios_base::failure ("basic_filebuf::underflow error reading the
    // file: Is a directory") once escaped the reader without saying which file.
    EXPECT_NE(std::string(e.what()).find(dir.string()), std::string::npos)
        << "BUG: read error without the file name: " << e.what();
  }
  EXPECT_TRUE(runtime);
  fs::remove_all(dir);
  std::istringstream bad("k,x,y\n");
  bad.setstate(std::ios::badbit);
  EXPECT_THROW(read_measurements_csv(bad, "m.csv", 5), std::runtime_error);
}

TEST(FileRobustness, SparseGigabyteFileIsRejectedAfterOneMebibyte) {
  const auto path = fs::temp_directory_path() / ("imfphd-robust-giga-" + std::to_string(::getpid()) + ".csv");
  {
    const int fd = ::open(path.c_str(), O_CREAT | O_WRONLY | O_TRUNC, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::write(fd, "k,x,y\n", 6), 6);
    ASSERT_EQ(::ftruncate(fd, off_t{1} << 30), 0);  // a hole of NUL bytes, no disk written
    ::close(fd);
  }
  const ParseError e = parse_error_of([&] { read_measurements_csv(path, 5); });
  EXPECT_EQ(e.where().file, path.string());
  EXPECT_EQ(e.where().line, 2u);
  EXPECT_EQ(e.where().column, CsvReader::kDefaultMaxLineBytes + 1);
  EXPECT_NE(e.message().find("line longer than"), std::string::npos);
  fs::remove(path);
}

using FuzzBody = void (*)(const std::uint8_t*, std::size_t);

// Runs in a death-test child, so a hang (alarm) or a crash fails one input instead of the suite.
[[noreturn]] void replay_in_child(FuzzBody body, const std::string& bytes) {
  ::alarm(30);
  try {
    body(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s\n", e.what());
    std::_Exit(2);
  }
  std::_Exit(0);
}

// Every file under `dir` through `body`; returns how many there were.
std::size_t replay(const fs::path& dir, FuzzBody body) {
  std::size_t count = 0;
  if (!fs::exists(dir)) return 0;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (!entry.is_regular_file()) continue;
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    EXPECT_EXIT(replay_in_child(body, bytes), ::testing::ExitedWithCode(0), "") << entry.path().string();
    ++count;
  }
  return count;
}

// Inputs the fuzzers found (reported to the lead); all are undefined behaviour that the clang
// fuzz build's UBSan reports, while this GCC build happens to get through them:
// - regressions/fuzz_filter_scan/grid_index_extent_overflow: points spanning more than DBL_MAX
//   make GridIndex::build cast NaN to size_t (include/imfphd/spatial/grid_index.hpp); with other
//   points it loops forever (NumericalExtremes.MeasurementsSpanningMoreThanDblMaxDoNotHang).
// - regressions/fuzz_scenario_toml/toml_unreachable_nonascii_whitespace: toml++ 3.3.0 reaches
//   TOML_UNREACHABLE in is_non_ascii_horizontal_whitespace for U+00A1..U+0499 where whitespace may
//   appear (for example 'name = \u0144').
// - regressions/fuzz_scenario_toml/toml_unreachable_control_char_in_string: a raw control
//   character in a one-line string let toml++ end the string where the non-ASCII scan did not, and
//   reach the same branch on U+013A; raw control characters are now rejected first.
// - regressions/fuzz_scenario_toml/toml_unreachable_multi_line_escape_non_ascii: in a multi-line
//   basic string, a backslash followed by U+0427 reached the same branch through toml++'s
//   line-ending-backslash check; that, and a non-ASCII character first after a line-ending
//   backslash, are now rejected first.
// - regressions/fuzz_scenario_toml/toml_unreachable_quote_after_a_values_point: `p_S = 0.'"` and
//   U+FEFB; the scan took the quote after the value's point for a dotted key's string, toml++ read
//   on through the value and tested U+FEFB. A '.' now opens a string only where a key stands.
TEST(FileRobustness, KeptFuzzInputsReplayCleanly) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  const auto run = [&](const std::string& target, FuzzBody body) {
    const std::size_t kept = replay(kDataDir / "regressions" / target, body);
    const std::size_t seeds = replay(kSourceDir / "fuzz/corpus" / target, body);
    EXPECT_GT(kept + seeds, 0u) << target << ": nothing to replay";
  };
  run("fuzz_csv", fuzz::csv_one_input);
  run("fuzz_scenario_toml", fuzz::scenario_toml_one_input);
  run("fuzz_filter_scan", fuzz::filter_scan_one_input);
}

}  // namespace
}  // namespace imfphd
