#include "imfphd/io/samples_csv.hpp"

#include <algorithm>
#include <string>
#include <vector>

#include "imfphd/core/error.hpp"
#include "imfphd/io/csv.hpp"

namespace imfphd {
namespace {
// Whether a field was meant as a number: a digit, or a point and a digit, after an optional
// sign, or nan or inf written whole (which the reader then rejects), spaces around it aside. A
// first line is a header only when none of its fields is: a sample with a typo ("1,2x"), an
// overflow ("1e400") or a hex value ("0x10") is then an error at its cell, where taking the line
// for a header dropped the sample without a word.
bool meant_as_number(std::string text) {
  const auto space = [](char c) { return c == ' ' || c == '\t'; };
  while (!text.empty() && space(text.back())) text.pop_back();
  text.erase(0, std::min(text.size(), text.find_first_not_of(" \t")));
  std::size_t i = text.size() > 1 && (text.front() == '+' || text.front() == '-') ? 1 : 0;
  const auto digit = [&](std::size_t at) { return at < text.size() && text[at] >= '0' && text[at] <= '9'; };
  if (digit(i) || (i < text.size() && text[i] == '.' && digit(i + 1))) return true;
  std::string rest = text.substr(i);
  for (char& c : rest) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
  return rest == "nan" || rest == "inf" || rest == "infinity" || rest.starts_with("nan(");
}
}  // namespace

Matrix read_samples_csv(std::istream& in, const std::string& source) {
  CsvReader reader(in, source);
  CsvRow row;
  std::vector<double> values;
  std::size_t d = 0;
  std::size_t rows = 0;
  bool first = true;
  bool header_seen = false;
  std::vector<std::string> names;  // the header's column names, or "sample" for each
  while (reader.next(row)) {
    if (first) {
      first = false;
      d = row.size();
      bool header = true;
      for (const auto& f : row.fields) header = header && !meant_as_number(f);
      names = header ? row.fields : std::vector<std::string>(d, "sample");
      header_seen = header;
      if (header) continue;
    }
    if (row.size() != d)
      reader.fail(row, std::min(row.size(), d),
                  "expected " + std::to_string(d) + " fields, found " + std::to_string(row.size()));
    try {
      for (std::size_t i = 0; i < d; ++i) values.push_back(reader.to_double(row, i, names[i]));
    } catch (const ParseError& e) {
      if (rows > 0 || header_seen) throw;
      throw ParseError(e.where(),
                       e.message() +
                           " (the first line is read as a sample, not a header, since a field of it "
                           "starts like a number)");
    }
    ++rows;
  }
  if (rows == 0) reader.fail(row.line + 1, 1, "no samples");
  Matrix out(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(d));
  for (std::size_t r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < d; ++c)
      out(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = values[r * d + c];
  return out;
}

Matrix read_samples_csv(const std::filesystem::path& path) {
  auto in = open_csv_file(path);
  return read_samples_csv(in, path.string());
}

}  // namespace imfphd
