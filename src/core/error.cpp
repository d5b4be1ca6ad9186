#include "imfphd/core/error.hpp"

namespace imfphd {
namespace {
std::string format_location(const SourceLocation& where, const std::string& message) {
  std::string out = where.file.empty() ? std::string("<input>") : where.file;
  if (where.line > 0) out += ":" + std::to_string(where.line);
  if (where.column > 0) out += ":" + std::to_string(where.column);
  return out + ": " + message;
}
}  // namespace

ParseError::ParseError(SourceLocation where, const std::string& message)
    : std::runtime_error(format_location(where, message)), where_(std::move(where)), message_(message) {}

}  // namespace imfphd
