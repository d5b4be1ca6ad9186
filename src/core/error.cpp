#include "imfphd/core/error.hpp"

#include <charconv>

namespace imfphd {
namespace {
std::string format_location(const SourceLocation& where, const std::string& message) {
  std::string out = where.file.empty() ? std::string("<input>") : where.file;
  if (where.line > 0) out += ":" + std::to_string(where.line);
  if (where.column > 0) out += ":" + std::to_string(where.column);
  return out + ": " + message;
}
}  // namespace

std::string format_number(double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof(buffer), value);
  return std::string(buffer, result.ptr);
}

ParseError::ParseError(SourceLocation where, const std::string& message)
    : std::runtime_error(format_location(where, message)), where_(std::move(where)), message_(message) {}

}  // namespace imfphd
