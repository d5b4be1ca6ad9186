#include "imfphd/core/error.hpp"
#include "imfphd/filters/phd_filter.hpp"

namespace imfphd {

std::unique_ptr<PhdFilter> make_filter(FilterKind kind, const TrackingModel& model) {
  if (kind == FilterKind::kSmcPhd) throw InvalidArgument("smc-phd is not available in this build yet");
  return make_gm_filter(kind, model);
}

}  // namespace imfphd
