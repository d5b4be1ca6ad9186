#include "imfphd/filters/filter_kind.hpp"

#include <array>
#include <utility>

#include "imfphd/core/error.hpp"

namespace imfphd {
namespace {
constexpr std::array<std::pair<FilterKind, std::string_view>, 6> kNames{{
    {FilterKind::kGmPhdNominal, "gmphd-nominal"},
    {FilterKind::kGmPhdMatched, "gmphd-matched"},
    {FilterKind::kImfGmPhd, "imf-gmphd"},
    {FilterKind::kImfGmPhdJoint, "imf-gmphd-joint"},
    {FilterKind::kMixtureGmPhd, "mixture-gmphd"},
    {FilterKind::kSmcPhd, "smc-phd"},
}};
}  // namespace

std::string_view filter_name(FilterKind kind) {
  for (const auto& [k, name] : kNames)
    if (k == kind) return name;
  return "unknown";
}

FilterKind parse_filter_kind(std::string_view name) {
  for (const auto& [k, n] : kNames)
    if (n == name) return k;
  throw InvalidArgument("unknown filter '" + std::string(name) + "' (known: " + filter_names() + ")");
}

std::vector<FilterKind> all_filter_kinds() {
  std::vector<FilterKind> out;
  for (const auto& [k, name] : kNames) out.push_back(k);
  return out;
}

std::string filter_names() {
  std::string out;
  for (const auto& [k, name] : kNames) out += (out.empty() ? "" : ", ") + std::string(name);
  return out;
}

FilterKind default_filter_kind() {
  return FilterKind::kMixtureGmPhd;
}

}  // namespace imfphd
