#pragma once
// Helpers shared by the CSV reader tests: substring assertions and catching the ParseError a
// reader is expected to throw.
#include <gtest/gtest.h>

#include <string>

#include "imfphd/core/error.hpp"

namespace imfphd::testing_support {

inline testing::AssertionResult contains(const std::string& text, const std::string& part) {
  if (text.find(part) != std::string::npos) return testing::AssertionSuccess();
  return testing::AssertionFailure() << "'" << text << "' does not contain '" << part << "'";
}

// The ParseError that read() throws; a test failure (and an empty error) if it throws none.
template <class Read>
ParseError expect_parse_error(Read&& read, const std::string& input) {
  try {
    read();
  } catch (const ParseError& e) {
    return e;
  }
  ADD_FAILURE() << "expected a ParseError for:\n" << input;
  return ParseError(SourceLocation{}, "");
}

}  // namespace imfphd::testing_support
