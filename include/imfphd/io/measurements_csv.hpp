#pragma once
// meas.csv (INTERFACES.md): header `k,x,y`, one row per measurement (clutter included),
// rows sorted by k; a scan without measurements has no row and reads as a 2 x 0 set.
// Exactly these columns, in any order.
#include <filesystem>
#include <istream>
#include <ostream>
#include <string>

#include "imfphd/core/truth.hpp"

namespace imfphd {

// Reads the measurements of a scenario of K scans (K is not stored in the file). Throws
// ParseError (file, line, column) on malformed input, std::runtime_error if unreadable.
MeasurementHistory read_measurements_csv(const std::filesystem::path& path, int K);
MeasurementHistory read_measurements_csv(std::istream& in, const std::string& source, int K);

// Writes `k,x,y` rows with round-trip precision. Throws InvalidArgument (before writing
// anything) unless every scan has 2 rows (or no columns) and finite entries; the path
// overload writes atomically (io/atomic_file.hpp).
void write_measurements_csv(std::ostream& out, const MeasurementHistory& measurements);
void write_measurements_csv(const std::filesystem::path& path, const MeasurementHistory& measurements);

}  // namespace imfphd
