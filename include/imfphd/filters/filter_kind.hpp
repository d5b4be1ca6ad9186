#pragma once
// The filters the project provides, by the names the command line and files use.
#include <string>
#include <string_view>
#include <vector>

namespace imfphd {

enum class FilterKind {
  kGmPhdNominal,   // GM-PHD with the mixture's dominant component as its Gaussian noise
  kGmPhdMatched,   // GM-PHD with the moment-matched Gaussian noise
  kImfGmPhd,       // IMF-GM-PHD (the paper)
  kImfGmPhdJoint,  // IMF-GM-PHD with the joint normaliser (ALGORITHMS.md section 3b)
  kMixtureGmPhd,   // exact mixture-likelihood GM-PHD
  kSmcPhd,         // particle PHD with the exact mixture likelihood
};

std::string_view filter_name(FilterKind kind);
// Throws InvalidArgument naming the unknown filter and listing the known ones.
FilterKind parse_filter_kind(std::string_view name);
// Every filter the library provides, in the order reports list them.
std::vector<FilterKind> all_filter_kinds();
// The names joined with ", " (for help texts and errors).
std::string filter_names();
// The filter to use when none is named (`imfphd track`): the exact mixture-likelihood GM-PHD, the
// most accurate across the clutter and outlier study of the README at about IMF-GM-PHD's cost.
FilterKind default_filter_kind();

}  // namespace imfphd
