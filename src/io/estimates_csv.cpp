#include "imfphd/io/estimates_csv.hpp"

#include <cmath>

#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/csv.hpp"

namespace imfphd {

EstimateHistory read_estimates_csv(std::istream& in, const std::string& source, int K) {
  ScanIndexChecker scans(K);
  CsvReader reader(in, source);
  const CsvHeader header(reader);
  const std::size_t k_col = header.require("k");
  const std::size_t px_col = header.require("px");
  const std::size_t py_col = header.require("py");
  const auto vx_col = header.find("vx");
  const auto vy_col = header.find("vy");
  const auto label_col = header.find("label");
  const auto w_col = header.find("w");

  EstimateHistory estimates;
  estimates.scans.resize(static_cast<std::size_t>(K));
  CsvRow row;
  while (reader.next(row)) {
    header.check_field_count(row);
    const int k = scans.check(reader, row, k_col);
    TargetEstimate estimate;
    estimate.x = Vector::Zero(4);
    estimate.x(0) = reader.to_double(row, px_col, "px");
    if (vx_col) estimate.x(1) = reader.to_double(row, *vx_col, "vx");
    estimate.x(2) = reader.to_double(row, py_col, "py");
    if (vy_col) estimate.x(3) = reader.to_double(row, *vy_col, "vy");
    if (label_col) estimate.label = reader.to_integer(row, *label_col, "label");
    if (w_col) estimate.w = reader.to_double(row, *w_col, "w");
    estimates.scans[static_cast<std::size_t>(k - 1)].push_back(std::move(estimate));
  }
  return estimates;
}

EstimateHistory read_estimates_csv(const std::filesystem::path& path, int K) {
  std::ifstream in = open_csv_file(path);
  return read_estimates_csv(in, path.string(), K);
}

void write_estimates_csv(std::ostream& out, const EstimateHistory& estimates) {
  for (std::size_t s = 0; s < estimates.scans.size(); ++s) {
    for (const TargetEstimate& estimate : estimates.scans[s]) {
      if (estimate.x.size() != 4 || !estimate.x.allFinite() || !std::isfinite(estimate.w)) {
        throw InvalidArgument("estimate of track " + std::to_string(estimate.label) + " at scan " +
                              std::to_string(s + 1) +
                              " is not a finite 4-vector [px, vx, py, vy] with finite weight");
      }
    }
  }
  std::string line = "k,px,vx,py,vy,label,w\n";
  out << line;
  for (std::size_t s = 0; s < estimates.scans.size(); ++s) {
    for (const TargetEstimate& estimate : estimates.scans[s]) {
      line.clear();
      append_number(line, static_cast<std::int64_t>(s + 1));
      for (int i = 0; i < 4; ++i) {
        line += ',';
        append_number(line, estimate.x(i));
      }
      line += ',';
      append_number(line, static_cast<std::int64_t>(estimate.label));
      line += ',';
      append_number(line, estimate.w);
      line += '\n';
      out << line;
    }
  }
}

void write_estimates_csv(const std::filesystem::path& path, const EstimateHistory& estimates) {
  write_file_atomically(path, [&estimates](std::ostream& out) { write_estimates_csv(out, estimates); });
}

}  // namespace imfphd
