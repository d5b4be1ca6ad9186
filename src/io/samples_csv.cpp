#include "imfphd/io/samples_csv.hpp"

#include <charconv>
#include <string>
#include <vector>

#include "imfphd/io/csv.hpp"

namespace imfphd {
namespace {
bool looks_numeric(const std::string& text) {
  double value = 0.0;
  const char* first = text.data() + (text.size() > 1 && text.front() == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(first, text.data() + text.size(), value);
  return ec == std::errc() && end == text.data() + text.size();
}
}  // namespace

Matrix read_samples_csv(std::istream& in, const std::string& source) {
  CsvReader reader(in, source);
  CsvRow row;
  std::vector<double> values;
  std::size_t d = 0;
  std::size_t rows = 0;
  bool first = true;
  std::vector<std::string> names;  // the header's column names, or "sample" for each
  while (reader.next(row)) {
    if (first) {
      first = false;
      d = row.size();
      bool header = false;
      for (const auto& f : row.fields) header = header || !looks_numeric(f);
      names = header ? row.fields : std::vector<std::string>(d, "sample");
      if (header) continue;
    }
    if (row.size() != d)
      reader.fail(row, std::min(row.size(), d),
                  "expected " + std::to_string(d) + " fields, found " + std::to_string(row.size()));
    for (std::size_t i = 0; i < d; ++i) values.push_back(reader.to_double(row, i, names[i]));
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
