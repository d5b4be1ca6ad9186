#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "imfphd/io/csv.hpp"

namespace imfphd {
namespace {

testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return testing::AssertionSuccess();
  return testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

template <class F>
ParseError parse_error_of(F&& f) {
  try {
    f();
  } catch (const ParseError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a ParseError";
  return ParseError(SourceLocation{}, "");
}

std::vector<CsvRow> read_all(const std::string& text,
                             std::size_t max_line_bytes = CsvReader::kDefaultMaxLineBytes) {
  std::istringstream in(text);
  CsvReader reader(in, "test.csv", max_line_bytes);
  std::vector<CsvRow> rows;
  CsvRow row;
  while (reader.next(row)) rows.push_back(row);
  return rows;
}

// Serves `size` bytes of 'x' without ever holding them, counting how many were taken.
class EndlessLineBuffer : public std::streambuf {
 public:
  explicit EndlessLineBuffer(std::size_t size) : remaining_(size) { chunk_.assign(4096, 'x'); }
  std::size_t served() const { return served_; }

 protected:
  int_type underflow() override {
    if (remaining_ == 0) return traits_type::eof();
    const std::size_t n = std::min(remaining_, chunk_.size());
    remaining_ -= n;
    served_ += n;
    setg(chunk_.data(), chunk_.data(), chunk_.data() + n);
    return traits_type::to_int_type(chunk_[0]);
  }

 private:
  std::string chunk_;
  std::size_t remaining_;
  std::size_t served_ = 0;
};

TEST(CsvReader, SplitsFieldsAndReportsLinesAndStartColumns) {
  const auto rows = read_all("a,bb,ccc\n1, 22 ,\t333\n");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].line, 1u);
  EXPECT_EQ(rows[0].fields, (std::vector<std::string>{"a", "bb", "ccc"}));
  EXPECT_EQ(rows[0].columns, (std::vector<std::size_t>{1, 3, 6}));
  EXPECT_EQ(rows[1].line, 2u);
  EXPECT_EQ(rows[1].fields, (std::vector<std::string>{"1", "22", "333"}));
  // Columns point at the trimmed text: "1, 22 ,\t333".
  EXPECT_EQ(rows[1].columns, (std::vector<std::size_t>{1, 4, 9}));
  EXPECT_EQ(rows[1].end_column, 12u);
}

TEST(CsvReader, StripsByteOrderMarkAndCarriageReturns) {
  const auto rows = read_all("\xEF\xBB\xBFk,x\r\n1,2\r\n");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[0].fields, (std::vector<std::string>{"k", "x"}));
  EXPECT_EQ(rows[0].columns[0], 1u);  // the mark does not count as a column
  EXPECT_EQ(rows[1].fields, (std::vector<std::string>{"1", "2"}));
}

TEST(CsvReader, SkipsBlankLinesButKeepsTheirLineNumbers) {
  const auto rows = read_all("a\n\n  \n\r\nb\n\n\n");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].fields[0], "b");
  EXPECT_EQ(rows[1].line, 5u);
}

TEST(CsvReader, LastLineWithoutNewlineIsRead) {
  const auto rows = read_all("a,b\n1,2");
  ASSERT_EQ(rows.size(), 2u);
  EXPECT_EQ(rows[1].fields[1], "2");
}

TEST(CsvReader, EmptyFieldsAreKept) {
  const auto rows = read_all("1,,3,\n");
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].fields, (std::vector<std::string>{"1", "", "3", ""}));
  EXPECT_EQ(rows[0].columns, (std::vector<std::size_t>{1, 3, 4, 6}));
}

TEST(CsvReader, QuotedFieldsAreUnquotedWithTheirCommasAndDoubledQuotes) {
  // As spreadsheets and CSV libraries quote: every field, or only those that need it.
  const auto rows = read_all("\"k\",\"x\" , \"a,b\"\n\"1\",\" 2 \",\"say \"\"hi\"\"\"\n\"\",3,\"\"\n");
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0].fields, (std::vector<std::string>{"k", "x", "a,b"}));
  EXPECT_EQ(rows[0].columns, (std::vector<std::size_t>{1, 5, 11}));  // at the opening quotes
  EXPECT_EQ(rows[0].end_column, 16u);
  EXPECT_EQ(rows[1].fields, (std::vector<std::string>{"1", " 2 ", "say \"hi\""}));
  EXPECT_EQ(rows[2].fields, (std::vector<std::string>{"", "3", ""}));
  EXPECT_EQ(rows[2].columns, (std::vector<std::size_t>{1, 4, 6}));
}

TEST(CsvReader, RejectsAnUnclosedQuoteAndTextAfterAClosingQuote) {
  const ParseError open = parse_error_of([] { read_all("k,x\n1,\"2\n"); });
  EXPECT_EQ(open.where().line, 2u);
  EXPECT_EQ(open.where().column, 3u);
  EXPECT_TRUE(contains(open.message(), "not closed"));
  const ParseError after = parse_error_of([] { read_all("k,x\n1,\"2\"5\n"); });
  EXPECT_EQ(after.where().line, 2u);
  EXPECT_EQ(after.where().column, 6u);
  EXPECT_TRUE(contains(after.message(), "after the closing quote"));
}

TEST(CsvReader, ColumnsCountUtf8CharactersNotBytes) {
  const auto rows = read_all("\xC3\xA9t\xC3\xA9,x\n");  // "été,x"
  ASSERT_EQ(rows.size(), 1u);
  EXPECT_EQ(rows[0].columns[1], 5u);
}

TEST(CsvReader, LineAtTheLimitIsAcceptedAndOneByteMoreIsRejected) {
  EXPECT_EQ(read_all("a\n0123456789\n", 10).size(), 2u);
  const ParseError e = parse_error_of([] { read_all("a\n0123456789X\n", 10); });
  EXPECT_EQ(e.where().file, "test.csv");
  EXPECT_EQ(e.where().line, 2u);
  EXPECT_EQ(e.where().column, 11u);
  EXPECT_TRUE(contains(e.message(), "line longer than 10 bytes"));
}

TEST(CsvReader, HugeLineIsRejectedWithoutReadingItAll) {
  constexpr std::size_t kSize = std::size_t{8} << 20;  // 8 MiB line, no newline
  EndlessLineBuffer buffer(kSize);
  std::istream in(&buffer);
  CsvReader reader(in, "huge.csv");
  CsvRow row;
  const ParseError e = parse_error_of([&] { reader.next(row); });
  EXPECT_EQ(e.where().line, 1u);
  EXPECT_TRUE(contains(e.message(), "line longer than 1048576 bytes"));
  // Only the limit plus one buffer chunk was pulled from the stream.
  EXPECT_LE(buffer.served(), CsvReader::kDefaultMaxLineBytes + 4096);
  EXPECT_LT(buffer.served(), kSize);
}

TEST(CsvReader, ParsesNumbersLocaleIndependently) {
  const auto rows = read_all("1.5,-2e3,+0.25,7,-12,+3\n");
  std::istringstream in;
  CsvReader reader(in, "s");
  EXPECT_EQ(reader.to_double(rows[0], 0, "a"), 1.5);
  EXPECT_EQ(reader.to_double(rows[0], 1, "a"), -2000.0);
  EXPECT_EQ(reader.to_double(rows[0], 2, "a"), 0.25);
  EXPECT_EQ(reader.to_integer(rows[0], 3, "a"), 7);
  EXPECT_EQ(reader.to_integer(rows[0], 4, "a"), -12);
  EXPECT_EQ(reader.to_integer(rows[0], 5, "a"), 3);
}

struct BadNumber {
  std::string text;
  std::string message;
};

TEST(CsvReader, RejectsBadDoublesAtTheirColumnQuotingTheText) {
  const std::vector<BadNumber> cases = {
      {"abc", "not a number in column 'px': 'abc'"},
      {"1e", "not a number in column 'px': '1e'"},
      {"0x10", "not a number in column 'px': '0x10'"},
      {"1.0.0", "not a number in column 'px': '1.0.0'"},
      {"nan", "NaN or infinity not allowed in column 'px': 'nan'"},
      {"-inf", "NaN or infinity not allowed in column 'px': '-inf'"},
      {"Infinity", "NaN or infinity not allowed"},
      {"1e400", "number out of the range of double in column 'px': '1e400'"},
      {"-1e400", "number out of the range of double"},
      {"", "empty value in column 'px'"},
      // A stray carriage return or other control character is shown, not printed raw.
      {"3\r4", "not a number in column 'px': '3\\r4'"},
      {"3\x01", "not a number in column 'px': '3\\x01'"},
  };
  for (const auto& c : cases) {
    const auto rows = read_all("9,  " + c.text + "\n");
    std::istringstream in;
    CsvReader reader(in, "n.csv");
    const ParseError e = parse_error_of([&] { reader.to_double(rows[0], 1, "px"); });
    EXPECT_EQ(e.where().line, 1u) << c.text;
    EXPECT_EQ(e.where().column, 5u) << c.text;
    EXPECT_TRUE(contains(e.message(), c.message)) << c.text;
  }
}

// Below the smallest double a number reads as the nearest one, as strtod and the scenario files
// read it: from_chars reports it out of range, like a number beyond the largest.
TEST(CsvReader, NumbersBelowTheSmallestDoubleReadAsTheNearest) {
  const auto rows = read_all("1e-400,-1e-400,4e-320,2.5e-324,1e-323\n");
  std::istringstream in;
  CsvReader reader(in, "n.csv");
  EXPECT_EQ(reader.to_double(rows[0], 0, "a"), 0.0);
  EXPECT_EQ(reader.to_double(rows[0], 1, "b"), 0.0);
  EXPECT_TRUE(std::signbit(reader.to_double(rows[0], 1, "b")));
  EXPECT_EQ(reader.to_double(rows[0], 2, "c"), 4e-320);
  EXPECT_EQ(reader.to_double(rows[0], 3, "d"), std::strtod("2.5e-324", nullptr));
  EXPECT_EQ(reader.to_double(rows[0], 4, "e"), 1e-323);
}

TEST(CsvReader, RejectsNonIntegers) {
  for (const std::string text : {"1.5", "1.0", "x", "", "1e3", "99999999999999999999"}) {
    const auto rows = read_all("0," + text + "\n");
    std::istringstream in;
    CsvReader reader(in, "n.csv");
    const ParseError e = parse_error_of([&] { reader.to_integer(rows[0], 1, "id"); });
    EXPECT_EQ(e.where().column, 3u) << text;
    EXPECT_TRUE(contains(e.message(), "'id'")) << text;
    EXPECT_TRUE(contains(e.message(), text.size() > 10 ? "out of range" : "must be an integer")) << text;
  }
}

TEST(CsvHeader, EmptyInputIsMissingHeader) {
  for (const std::string text : {"", "\n\n", "\xEF\xBB\xBF", " \r\n"}) {
    std::istringstream in(text);
    CsvReader reader(in, "e.csv");
    const ParseError e = parse_error_of([&] { CsvHeader header(reader); });
    EXPECT_EQ(e.where().line, 1u);
    EXPECT_EQ(e.where().column, 1u);
    EXPECT_TRUE(contains(e.message(), "empty file: missing header"));
  }
}

TEST(CsvHeader, FindsColumnsByNameAndRejectsDuplicates) {
  std::istringstream in("y, k ,x\n");
  CsvReader reader(in, "h.csv");
  const CsvHeader header(reader);
  EXPECT_EQ(header.require("k"), 1u);
  EXPECT_EQ(header.find("x"), std::optional<std::size_t>(2));
  EXPECT_FALSE(header.find("z").has_value());
  const ParseError missing = parse_error_of([&] { header.require("z"); });
  EXPECT_EQ(missing.where().line, 1u);
  EXPECT_TRUE(contains(missing.message(), "missing required column 'z'"));

  std::istringstream dup("k,x,y,x\n");
  CsvReader dup_reader(dup, "h.csv");
  const ParseError e = parse_error_of([&] { CsvHeader h(dup_reader); });
  EXPECT_EQ(e.where().column, 7u);
  EXPECT_TRUE(contains(e.message(), "duplicate column 'x' (first at column 3)"));
}

TEST(CsvHeader, RejectsUnknownColumnsAtTheirPosition) {
  std::istringstream in("k,x,y,z\n");
  CsvReader reader(in, "h.csv");
  const CsvHeader header(reader);
  const ParseError e = parse_error_of([&] { header.reject_unknown({"k", "x", "y"}); });
  EXPECT_EQ(e.where().column, 7u);
  EXPECT_TRUE(contains(e.message(), "unexpected column 'z' (expected k,x,y)"));
}

TEST(CsvHeader, ChecksFieldCountOfRows) {
  std::istringstream in("k,x,y\n1,2\n1,2,3,4\n");
  CsvReader reader(in, "c.csv");
  const CsvHeader header(reader);
  CsvRow row;
  ASSERT_TRUE(reader.next(row));
  ParseError e = parse_error_of([&] { header.check_field_count(row); });
  EXPECT_EQ(e.where().line, 2u);
  EXPECT_EQ(e.where().column, 4u);  // just past "1,2"
  EXPECT_TRUE(contains(e.message(), "expected 3 fields, found 2 (truncated line?)"));
  ASSERT_TRUE(reader.next(row));
  e = parse_error_of([&] { header.check_field_count(row); });
  EXPECT_EQ(e.where().line, 3u);
  EXPECT_EQ(e.where().column, 7u);  // the extra field
  EXPECT_TRUE(contains(e.message(), "expected 3 fields, found 4"));
}

TEST(ScanIndexChecker, AcceptsSortedKInRangeAndRejectsTheRest) {
  const auto rows = read_all("1\n1\n3\n0\n4\n2\n");
  std::istringstream in;
  CsvReader reader(in, "k.csv");
  ScanIndexChecker scans(3);
  EXPECT_EQ(scans.check(reader, rows[0], 0), 1);
  EXPECT_EQ(scans.check(reader, rows[1], 0), 1);
  EXPECT_EQ(scans.check(reader, rows[2], 0), 3);
  ParseError e = parse_error_of([&] { scans.check(reader, rows[3], 0); });
  EXPECT_EQ(e.where().line, 4u);
  EXPECT_TRUE(contains(e.message(), "k = 0 is outside 1..K (K = 3 scans)"));
  e = parse_error_of([&] { scans.check(reader, rows[4], 0); });
  EXPECT_TRUE(contains(e.message(), "k = 4 is outside 1..K"));
  e = parse_error_of([&] { scans.check(reader, rows[5], 0); });
  EXPECT_EQ(e.where().line, 6u);
  EXPECT_TRUE(contains(e.message(), "k = 2 after k = 3: rows must be sorted by k"));
  EXPECT_THROW(ScanIndexChecker(-1), InvalidArgument);
}

TEST(AppendNumber, ShortestTextRoundTripsExactly) {
  const double values[] = {0.1,
                           1.0 / 3.0,
                           -2.5e-7,
                           1e300,
                           std::numeric_limits<double>::max(),
                           std::numeric_limits<double>::denorm_min(),
                           std::numeric_limits<double>::min(),
                           -0.0,
                           123456789.123456789};
  std::istringstream in;
  CsvReader reader(in, "r");
  for (const double value : values) {
    std::string text;
    append_number(text, value);
    CsvRow row;
    row.line = 1;
    row.fields = {text};
    row.columns = {1};
    const double back = reader.to_double(row, 0, "v");
    EXPECT_EQ(back, value) << text;
    EXPECT_EQ(std::signbit(back), std::signbit(value)) << text;
  }
  std::string text;
  append_number(text, std::int64_t{-42});
  EXPECT_EQ(text, "-42");
}

}  // namespace
}  // namespace imfphd
