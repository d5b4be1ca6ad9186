#pragma once
// est.csv (INTERFACES.md): header `k,px,vx,py,vy,label` then optional columns (we write
// `w`), one row per extracted target per scan, rows sorted by k.
//
// The reader accepts files from other tools: only `k,px,py` are required, columns may come
// in any order, and unknown columns are ignored. A missing `vx`/`vy` reads as 0, a missing
// `label` as kNoLabel, a missing `w` as 1.
#include <filesystem>
#include <istream>
#include <ostream>
#include <string>

#include "imfphd/core/estimate.hpp"

namespace imfphd {

// Reads the estimates of a scenario of K scans; x = [px, vx, py, vy]. Throws ParseError
// (file, line, column) on malformed input, std::runtime_error if unreadable.
EstimateHistory read_estimates_csv(const std::filesystem::path& path, int K);
EstimateHistory read_estimates_csv(std::istream& in, const std::string& source, int K);

// Writes `k,px,vx,py,vy,label,w` with round-trip precision. Throws InvalidArgument (before
// writing anything) for a state that is not a finite 4-vector or a non-finite w; the path
// overload writes atomically (io/atomic_file.hpp).
void write_estimates_csv(std::ostream& out, const EstimateHistory& estimates);
void write_estimates_csv(const std::filesystem::path& path, const EstimateHistory& estimates);

}  // namespace imfphd
