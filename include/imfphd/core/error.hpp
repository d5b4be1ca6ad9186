#pragma once
// Errors the library throws. Every message names what is wrong and, where the input came
// from a file, the file, line and column, so the CLI can print it as one line.
#include <cstddef>
#include <stdexcept>
#include <string>

namespace imfphd {

// Invalid model, parameter or argument passed to the library.
class InvalidArgument : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

// Work stopped because the caller's cancel flag was set (say, on Ctrl-C); it produced nothing.
class Cancelled : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Position in a text input, 1-based; 0 means unknown.
struct SourceLocation {
  std::string file;
  std::size_t line = 0;
  std::size_t column = 0;
};

// Malformed input file (CSV, TOML). what() reads "file:line:column: message".
class ParseError : public std::runtime_error {
 public:
  ParseError(SourceLocation where, const std::string& message);
  const SourceLocation& where() const noexcept { return where_; }
  const std::string& message() const noexcept { return message_; }

 private:
  SourceLocation where_;
  std::string message_;
};

// A number as an error message shows it: the shortest text that reads back as the same double.
std::string format_number(double value);

}  // namespace imfphd
