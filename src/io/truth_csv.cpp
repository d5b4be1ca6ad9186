#include "imfphd/io/truth_csv.hpp"

#include <cmath>
#include <limits>
#include <string_view>
#include <unordered_map>

#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/csv.hpp"

namespace imfphd {

Truth read_truth_csv(std::istream& in, const std::string& source, int K) {
  ScanIndexChecker scans(K);
  CsvReader reader(in, source);
  const CsvHeader header(reader);
  const std::size_t k_col = header.require("k");
  const std::size_t id_col = header.require("id");
  const std::size_t state_cols[4] = {header.require("px"), header.require("vx"), header.require("py"),
                                     header.require("vy")};
  header.reject_unknown({"k", "id", "px", "vx", "py", "vy"});
  static constexpr std::string_view kStateNames[4] = {"px", "vx", "py", "vy"};

  Truth truth;
  truth.scans.resize(static_cast<std::size_t>(K));
  // Line of each id in the current scan, to point at both rows of a repeated id.
  std::unordered_map<int, std::size_t> id_lines;
  int current_k = 0;
  CsvRow row;
  while (reader.next(row)) {
    header.check_field_count(row);
    const int k = scans.check(reader, row, k_col);
    if (k != current_k) {
      id_lines.clear();
      current_k = k;
    }
    const std::int64_t id = reader.to_integer(row, id_col, "id");
    if (id < std::numeric_limits<int>::min() || id > std::numeric_limits<int>::max()) {
      reader.fail(row, id_col, "target id " + std::to_string(id) + " out of range");
    }
    const auto [it, inserted] = id_lines.emplace(static_cast<int>(id), row.line);
    if (!inserted) {
      reader.fail(row, id_col,
                  "duplicate target id " + std::to_string(id) + " in scan k = " + std::to_string(k) +
                      " (first at line " + std::to_string(it->second) + ")");
    }
    TargetState target;
    target.id = static_cast<int>(id);
    target.x.resize(4);
    for (int i = 0; i < 4; ++i) target.x(i) = reader.to_double(row, state_cols[i], kStateNames[i]);
    truth.scans[static_cast<std::size_t>(k - 1)].push_back(std::move(target));
  }
  return truth;
}

Truth read_truth_csv(const std::filesystem::path& path, int K) {
  std::ifstream in = open_csv_file(path);
  return read_truth_csv(in, path.string(), K);
}

void write_truth_csv(std::ostream& out, const Truth& truth) {
  for (std::size_t s = 0; s < truth.scans.size(); ++s) {
    for (const TargetState& target : truth.scans[s]) {
      if (target.x.size() != 4 || !target.x.allFinite()) {
        throw InvalidArgument("truth state of target " + std::to_string(target.id) + " at scan " +
                              std::to_string(s + 1) + " is not a finite 4-vector [px, vx, py, vy]");
      }
    }
  }
  std::string line = "k,id,px,vx,py,vy\n";
  out << line;
  for (std::size_t s = 0; s < truth.scans.size(); ++s) {
    for (const TargetState& target : truth.scans[s]) {
      line.clear();
      append_number(line, static_cast<std::int64_t>(s + 1));
      line += ',';
      append_number(line, static_cast<std::int64_t>(target.id));
      for (int i = 0; i < 4; ++i) {
        line += ',';
        append_number(line, target.x(i));
      }
      line += '\n';
      out << line;
    }
  }
}

void write_truth_csv(const std::filesystem::path& path, const Truth& truth) {
  write_file_atomically(path, [&truth](std::ostream& out) { write_truth_csv(out, truth); });
}

}  // namespace imfphd
