#pragma once
// Noise samples for mixture fitting: CSV with one column per measurement axis and one row per
// sample. A header line is optional: a first line none of whose fields was meant as a number (a
// digit, or a point and a digit, after an optional sign; nan or inf); a first line that holds a
// number is a sample, and a bad field in it is an error at its cell.
#include <filesystem>
#include <istream>
#include <string>

#include "imfphd/core/types.hpp"

namespace imfphd {

// Returns the samples as an N x d matrix; ParseError with line and column on bad input.
Matrix read_samples_csv(const std::filesystem::path& path);
Matrix read_samples_csv(std::istream& in, const std::string& source);

}  // namespace imfphd
