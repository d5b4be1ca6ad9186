#pragma once
// A small CSV tokenizer shared by the truth, measurement and estimate readers
// (INTERFACES.md "Files"): comma separated, '.' decimal point, one header line; a field may be
// quoted (RFC 4180, on one line: "" inside stands for one quote), as other tools often write. It reads with a
// bounded line buffer, so a corrupt multi-gigabyte "line" is rejected after max_line_bytes instead of being
// loaded.
//
// Accepted: a UTF-8 byte order mark at the start, CRLF or LF line ends, blank lines
// (skipped, anywhere), spaces and tabs around fields.
// Columns in error locations are 1-based character (UTF-8 code point) columns where the
// offending field starts, after trimming; the byte order mark does not count.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "imfphd/core/error.hpp"

namespace imfphd {

// One non-blank line split at commas.
struct CsvRow {
  std::size_t line = 0;              // 1-based line number in the source
  std::vector<std::string> fields;   // field texts: trimmed, or as written between their quotes
  std::vector<std::size_t> columns;  // 1-based character column where each field starts (its quote)
  std::size_t end_column = 1;        // column just past the last character of the line

  std::size_t size() const { return fields.size(); }
};

class CsvReader {
 public:
  static constexpr std::size_t kDefaultMaxLineBytes = std::size_t{1} << 20;  // 1 MiB

  // `source` names the input in error messages (usually the file path).
  CsvReader(std::istream& in, std::string source, std::size_t max_line_bytes = kDefaultMaxLineBytes);

  // Reads the next non-blank line into `row`; false at end of input. Throws ParseError
  // for a line longer than max_line_bytes, std::runtime_error on a stream read error.
  bool next(CsvRow& row);

  const std::string& source() const { return source_; }

  [[noreturn]] void fail(std::size_t line, std::size_t column, const std::string& message) const;
  [[noreturn]] void fail(const CsvRow& row, std::size_t field, const std::string& message) const;

  // Field conversions; each throws ParseError at the field on bad text. `name` is the column
  // name used in the message. Numbers are parsed with std::from_chars (locale independent).
  double to_double(const CsvRow& row, std::size_t field, std::string_view name) const;  // finite only
  std::int64_t to_integer(const CsvRow& row, std::size_t field, std::string_view name) const;

 private:
  bool read_line(std::string& line);

  std::istream& in_;
  std::string source_;
  std::size_t max_line_bytes_;
  std::size_t line_number_ = 0;
  bool at_start_ = true;
};

// Column names of a header row, looked up by name. Rejects empty input and duplicate names.
class CsvHeader {
 public:
  // Reads the first non-blank line of `reader` as the header.
  explicit CsvHeader(CsvReader& reader);

  std::optional<std::size_t> find(std::string_view name) const;
  // Index of `name`; throws ParseError "missing required column 'name'" at the header line.
  std::size_t require(std::string_view name) const;
  // Throws ParseError at the first column whose name is not in `allowed`.
  void reject_unknown(const std::vector<std::string_view>& allowed) const;

  const CsvRow& row() const { return row_; }
  std::size_t size() const { return row_.size(); }

  // Throws ParseError unless `row` has exactly one field per header column.
  void check_field_count(const CsvRow& row) const;

 private:
  const CsvReader& reader_;
  CsvRow row_;
};

// Checks and tracks the scan index k of successive rows: an integer in 1..K, never decreasing.
class ScanIndexChecker {
 public:
  explicit ScanIndexChecker(int K);
  // Returns k of the field, throwing ParseError for a non-integer, out-of-range or decreasing k.
  int check(const CsvReader& reader, const CsvRow& row, std::size_t field);

 private:
  int K_;
  int last_k_ = 0;
};

// Opens `path` for reading; throws std::runtime_error naming it if it cannot be opened.
std::ifstream open_csv_file(const std::filesystem::path& path);

// Shortest text that reads back to exactly `value` (std::to_chars), appended to `out`.
void append_number(std::string& out, double value);
void append_number(std::string& out, std::int64_t value);

}  // namespace imfphd
