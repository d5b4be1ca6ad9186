#pragma once
// The imfphd command line: a thin layer that parses options, calls the library and reports.
namespace imfphd::cli {

// Runs the command line; returns the process exit status (0 success, 1 bad input or failure,
// 2 usage error, 130 interrupted).
int run(int argc, char** argv);

}  // namespace imfphd::cli
