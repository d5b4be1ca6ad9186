#include "imfphd/filters/phd_filter.hpp"
#include "imfphd/filters/smc_phd.hpp"

namespace imfphd {

std::unique_ptr<PhdFilter> make_filter(FilterKind kind, const TrackingModel& model) {
  if (kind == FilterKind::kSmcPhd) return make_smc_phd_filter(model);
  return make_gm_filter(kind, model);
}

}  // namespace imfphd
