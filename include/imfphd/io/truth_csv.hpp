#pragma once
// truth.csv (INTERFACES.md): header `k,id,px,vx,py,vy`, one row per live target per scan,
// rows sorted by k; x = [px, vx, py, vy]. Exactly these columns, in any order.
#include <filesystem>
#include <istream>
#include <ostream>
#include <string>

#include "imfphd/core/truth.hpp"

namespace imfphd {

// Reads a truth file for a scenario of K scans (K is not stored in the file). Throws
// ParseError (file, line, column) on malformed input, including a target id repeated
// within one scan, and std::runtime_error if the file cannot be read.
Truth read_truth_csv(const std::filesystem::path& path, int K);
Truth read_truth_csv(std::istream& in, const std::string& source, int K);

// Writes the columns in the order above with round-trip precision. Throws InvalidArgument
// (before writing anything) for a state that is not a finite 4-vector; the path overload
// writes atomically (io/atomic_file.hpp).
void write_truth_csv(std::ostream& out, const Truth& truth);
void write_truth_csv(const std::filesystem::path& path, const Truth& truth);

}  // namespace imfphd
