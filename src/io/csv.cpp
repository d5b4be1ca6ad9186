#include "imfphd/io/csv.hpp"

#include <locale.h>  // newlocale, strtod_l (POSIX)
#include <stdlib.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace imfphd {
namespace {

bool is_blank(char c) {
  return c == ' ' || c == '\t';
}

// UTF-8 continuation bytes do not start a character, so they do not advance the column.
bool starts_character(char c) {
  return (static_cast<unsigned char>(c) & 0xC0U) != 0x80U;
}

std::size_t character_count(std::string_view text) {
  return static_cast<std::size_t>(std::count_if(text.begin(), text.end(), starts_character));
}

// Field text as quoted in messages, shortened so an error stays one readable line. Control
// characters are shown escaped: a stray carriage return ('3\r') would otherwise look like '3'.
std::string quote_text(std::string_view text) {
  constexpr std::size_t kMaxShown = 40;
  std::string out(1, '\'');
  for (const char c : text.substr(0, kMaxShown)) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\r')
      out.append("\\r");
    else if (c == '\t')
      out.append("\\t");
    else if (u < 0x20 || u == 0x7f) {
      constexpr char kHex[] = "0123456789abcdef";
      out.append("\\x");
      out.push_back(kHex[u >> 4]);
      out.push_back(kHex[u & 0xf]);
    } else {
      out.push_back(c);
    }
  }
  if (text.size() > kMaxShown) out.append("...");
  out.push_back('\'');
  return out;
}

// from_chars rejects a leading '+', which other tools may write.
std::string_view without_plus(std::string_view text) {
  if (text.size() > 1 && text.front() == '+' && text[1] != '-' && text[1] != '+') text.remove_prefix(1);
  return text;
}

}  // namespace

CsvReader::CsvReader(std::istream& in, std::string source, std::size_t max_line_bytes)
    : in_(in), source_(std::move(source)), max_line_bytes_(max_line_bytes) {
  if (in_.rdbuf() == nullptr || in_.fail()) throw std::runtime_error(source_ + ": cannot read input");
}

void CsvReader::fail(std::size_t line, std::size_t column, const std::string& message) const {
  throw ParseError(SourceLocation{source_, line, column}, message);
}

void CsvReader::fail(const CsvRow& row, std::size_t field, const std::string& message) const {
  fail(row.line, field < row.columns.size() ? row.columns[field] : row.end_column, message);
}

bool CsvReader::read_line(std::string& line) {
  line.clear();
  std::streambuf& buffer = *in_.rdbuf();
  constexpr auto kEof = std::char_traits<char>::eof();
  bool any = false;
  for (;;) {
    std::char_traits<char>::int_type c = kEof;
    try {
      c = buffer.sbumpc();
    } catch (const std::exception& e) {
      throw std::runtime_error(source_ + ": read error (" + e.what() + ")");
    }
    if (c == kEof) {
      in_.setstate(std::ios::eofbit);
      break;
    }
    any = true;
    if (c == '\n') break;
    line.push_back(std::char_traits<char>::to_char_type(c));
    if (line.size() > max_line_bytes_) {
      // Stop here: the rest of the line is never read into memory.
      fail(line_number_ + 1, character_count(line),
           "line longer than " + std::to_string(max_line_bytes_) + " bytes");
    }
  }
  if (!any) return false;
  ++line_number_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (at_start_) {
    at_start_ = false;
    if (line.starts_with("\xEF\xBB\xBF")) line.erase(0, 3);
  }
  return true;
}

bool CsvReader::next(CsvRow& row) {
  std::string line;
  for (;;) {
    if (!read_line(line)) return false;
    if (!std::all_of(line.begin(), line.end(), is_blank)) break;
  }
  row.line = line_number_;
  row.fields.clear();
  row.columns.clear();
  std::size_t column = 1;  // character column of line[pos]
  std::size_t pos = 0;
  const auto advance_to = [&](std::size_t to) {  // moves pos (and column) forward to `to`
    column += character_count(std::string_view(line).substr(pos, to - pos));
    pos = to;
  };
  for (;;) {
    while (pos < line.size() && is_blank(line[pos])) advance_to(pos + 1);
    row.columns.push_back(column);
    if (pos < line.size() && line[pos] == '"') {
      // A quoted field (as spreadsheets and CSV libraries write them): its text is kept as it
      // is between the quotes, "" stands for one quote, and only blanks may follow the closing
      // quote before the comma. A field cannot span lines: the formats hold numbers and names.
      const std::size_t opening_column = column;
      advance_to(pos + 1);
      std::string text;
      for (;;) {
        const std::size_t quote = line.find('"', pos);
        if (quote == std::string::npos)
          fail(row.line, opening_column, "quoted field not closed on its line (a '\"' is missing)");
        text.append(line, pos, quote - pos);
        advance_to(quote + 1);
        if (pos < line.size() && line[pos] == '"') {
          text.push_back('"');
          advance_to(pos + 1);
          continue;
        }
        break;
      }
      while (pos < line.size() && is_blank(line[pos])) advance_to(pos + 1);
      if (pos < line.size() && line[pos] != ',')
        fail(row.line, column, "unexpected text after the closing quote of a quoted field");
      row.fields.push_back(std::move(text));
    } else {
      std::size_t end = line.find(',', pos);
      if (end == std::string::npos) end = line.size();
      std::size_t last = end;
      while (last > pos && is_blank(line[last - 1])) --last;
      row.fields.emplace_back(line, pos, last - pos);
      advance_to(end);
    }
    if (pos == line.size()) break;
    advance_to(pos + 1);  // the comma
  }
  row.end_column = column;
  return true;
}

double CsvReader::to_double(const CsvRow& row, std::size_t field, std::string_view name) const {
  const std::string& text = row.fields.at(field);
  const std::string column_name(name);
  if (text.empty()) fail(row, field, "empty value in column '" + column_name + "', expected a number");
  const std::string_view digits = without_plus(text);
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::invalid_argument || ptr != digits.data() + digits.size()) {
    fail(row, field, "not a number in column '" + column_name + "': " + quote_text(text));
  }
  if (ec == std::errc::result_out_of_range) {
    // from_chars reports underflow as out of range too. A number below the smallest double reads as
    // the nearest one (0 or a subnormal), as strtod and the scenario files read it; only a number
    // beyond the largest is an error.
    // strtod_l in the C locale: a user's locale may read the decimal point as something else.
    static const locale_t c_locale = newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(nullptr));
    const double nearest = c_locale != static_cast<locale_t>(nullptr)
                               ? strtod_l(std::string(digits).c_str(), nullptr, c_locale)
                               : HUGE_VAL;
    if (!(std::abs(nearest) <= 1.0))
      fail(row, field,
           "number out of the range of double in column '" + column_name + "': " + quote_text(text));
    value = nearest;
  }
  if (!std::isfinite(value)) {
    fail(row, field, "NaN or infinity not allowed in column '" + column_name + "': " + quote_text(text));
  }
  return value;
}

std::int64_t CsvReader::to_integer(const CsvRow& row, std::size_t field, std::string_view name) const {
  const std::string& text = row.fields.at(field);
  const std::string column_name(name);
  const std::string_view digits = without_plus(text);
  std::int64_t value = 0;
  const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), value);
  if (ec == std::errc::invalid_argument || ptr != digits.data() + digits.size() || digits.empty()) {
    fail(row, field, "column '" + column_name + "' must be an integer, found " + quote_text(text));
  }
  if (ec == std::errc::result_out_of_range) {
    fail(row, field, "integer out of range in column '" + column_name + "': " + quote_text(text));
  }
  return value;
}

CsvHeader::CsvHeader(CsvReader& reader) : reader_(reader) {
  if (!reader.next(row_)) reader.fail(1, 1, "empty file: missing header line");
  // A first line of numbers only is data where the column names belong.
  const bool all_numbers = std::all_of(row_.fields.begin(), row_.fields.end(), [](const std::string& f) {
    const std::string_view text = without_plus(f);
    double value = 0.0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
    return !text.empty() && ec != std::errc::invalid_argument && end == text.data() + text.size();
  });
  if (all_numbers)
    reader.fail(row_, 0, "missing header line: the first line holds numbers, not column names");
  for (std::size_t i = 0; i < row_.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (row_.fields[i] == row_.fields[j]) {
        reader.fail(row_, i,
                    "duplicate column '" + row_.fields[i] + "' (first at column " +
                        std::to_string(row_.columns[j]) + ")");
      }
    }
  }
}

std::optional<std::size_t> CsvHeader::find(std::string_view name) const {
  const auto it = std::find(row_.fields.begin(), row_.fields.end(), name);
  if (it == row_.fields.end()) return std::nullopt;
  return static_cast<std::size_t>(it - row_.fields.begin());
}

std::size_t CsvHeader::require(std::string_view name) const {
  const auto index = find(name);
  if (!index) reader_.fail(row_.line, 1, "missing required column '" + std::string(name) + "' in header");
  return *index;
}

void CsvHeader::reject_unknown(const std::vector<std::string_view>& allowed) const {
  for (std::size_t i = 0; i < row_.size(); ++i) {
    if (std::find(allowed.begin(), allowed.end(), row_.fields[i]) != allowed.end()) continue;
    std::string expected;
    for (const auto name : allowed) {
      if (!expected.empty()) expected.push_back(',');
      expected.append(name);
    }
    reader_.fail(row_, i, "unexpected column " + quote_text(row_.fields[i]) + " (expected " + expected + ")");
  }
}

void CsvHeader::check_field_count(const CsvRow& row) const {
  const std::string expected =
      "expected " + std::to_string(size()) + " fields, found " + std::to_string(row.size());
  if (row.size() < size()) reader_.fail(row.line, row.end_column, expected + " (truncated line?)");
  if (row.size() > size()) reader_.fail(row, size(), expected);
}

ScanIndexChecker::ScanIndexChecker(int K) : K_(K) {
  if (K < 0) throw InvalidArgument("number of scans K must be non-negative, got " + std::to_string(K));
}

int ScanIndexChecker::check(const CsvReader& reader, const CsvRow& row, std::size_t field) {
  const std::int64_t k = reader.to_integer(row, field, "k");
  if (k < 1 || k > K_) {
    reader.fail(row, field,
                "k = " + std::to_string(k) + " is outside 1..K (K = " + std::to_string(K_) + " scans)");
  }
  if (k < last_k_) {
    reader.fail(
        row, field,
        "k = " + std::to_string(k) + " after k = " + std::to_string(last_k_) + ": rows must be sorted by k");
  }
  last_k_ = static_cast<int>(k);
  return last_k_;
}

std::ifstream open_csv_file(const std::filesystem::path& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw std::runtime_error("cannot read " + path.string() + ": it is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int error = errno;
    throw std::runtime_error("cannot open " + path.string() + " for reading (" + std::strerror(error) + ")");
  }
  return in;
}

void append_number(std::string& out, double value) {
  std::array<char, 64> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

void append_number(std::string& out, std::int64_t value) {
  std::array<char, 32> buffer{};
  const auto result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  out.append(buffer.data(), result.ptr);
}

}  // namespace imfphd
