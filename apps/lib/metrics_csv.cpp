#include "metrics_csv.hpp"

#include "imfphd/io/csv.hpp"

namespace imfphd::cli {

void write_scan_metrics_csv(std::ostream& out, const RunMetrics& metrics) {
  std::string text =
      "k,ospa,ospa_loc,ospa_card,gospa,gospa_loc,gospa_missed,gospa_false,card_true,card_est\n";
  for (const auto& s : metrics.scans) {
    append_number(text, static_cast<std::int64_t>(s.k));
    for (double v : {s.ospa, s.ospa_localisation, s.ospa_cardinality, s.gospa, s.gospa_localisation,
                     s.gospa_missed, s.gospa_false, s.true_cardinality, s.estimated_cardinality}) {
      text += ',';
      append_number(text, v);
    }
    text += '\n';
  }
  out << text;
}

}  // namespace imfphd::cli
