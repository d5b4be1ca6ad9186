#include "imfphd/io/measurements_csv.hpp"

#include <vector>

#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/csv.hpp"

namespace imfphd {

MeasurementHistory read_measurements_csv(std::istream& in, const std::string& source, int K) {
  ScanIndexChecker scans(K);
  CsvReader reader(in, source);
  const CsvHeader header(reader);
  const std::size_t k_col = header.require("k");
  const std::size_t x_col = header.require("x");
  const std::size_t y_col = header.require("y");
  header.reject_unknown({"k", "x", "y"});

  // Collected per scan first: the column count of each set is known only at the end.
  std::vector<std::vector<double>> coordinates(static_cast<std::size_t>(K));
  CsvRow row;
  while (reader.next(row)) {
    header.check_field_count(row);
    const int k = scans.check(reader, row, k_col);
    auto& scan = coordinates[static_cast<std::size_t>(k - 1)];
    scan.push_back(reader.to_double(row, x_col, "x"));
    scan.push_back(reader.to_double(row, y_col, "y"));
  }
  MeasurementHistory measurements;
  measurements.scans.reserve(coordinates.size());
  for (const auto& scan : coordinates) {
    const auto m = static_cast<Eigen::Index>(scan.size() / 2);
    measurements.scans.emplace_back(Eigen::Map<const Matrix>(scan.data(), 2, m));
  }
  return measurements;
}

MeasurementHistory read_measurements_csv(const std::filesystem::path& path, int K) {
  std::ifstream in = open_csv_file(path);
  return read_measurements_csv(in, path.string(), K);
}

void write_measurements_csv(std::ostream& out, const MeasurementHistory& measurements) {
  for (std::size_t s = 0; s < measurements.scans.size(); ++s) {
    const MeasurementSet& Z = measurements.scans[s];
    if ((Z.rows() != 2 && Z.cols() != 0) || !Z.allFinite()) {
      throw InvalidArgument("measurements of scan " + std::to_string(s + 1) +
                            " are not a finite 2 x m matrix (got " + std::to_string(Z.rows()) + " x " +
                            std::to_string(Z.cols()) + ")");
    }
  }
  std::string line = "k,x,y\n";
  out << line;
  for (std::size_t s = 0; s < measurements.scans.size(); ++s) {
    const MeasurementSet& Z = measurements.scans[s];
    for (Eigen::Index j = 0; j < Z.cols(); ++j) {
      line.clear();
      append_number(line, static_cast<std::int64_t>(s + 1));
      line += ',';
      append_number(line, Z(0, j));
      line += ',';
      append_number(line, Z(1, j));
      line += '\n';
      out << line;
    }
  }
}

void write_measurements_csv(const std::filesystem::path& path, const MeasurementHistory& measurements) {
  write_file_atomically(path,
                        [&measurements](std::ostream& out) { write_measurements_csv(out, measurements); });
}

}  // namespace imfphd
