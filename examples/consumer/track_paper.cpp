// An outside project using the installed imfphd package: simulate one run of the paper's
// scenario, track it with IMF-GM-PHD and the matched GM-PHD, and print their mean OSPA.
#include <imfphd/imfphd.hpp>  // the whole public API
#include <iostream>

int main() {
  const imfphd::Scenario scenario = imfphd::paper_scenario();
  const imfphd::SimulatedRun run = imfphd::simulate_run(scenario, /*master_seed=*/7, /*run=*/0);
  for (const auto kind : {imfphd::FilterKind::kGmPhdMatched, imfphd::FilterKind::kImfGmPhd}) {
    // The scenario's true noise mixture is handed to the filter (the "oracle" setting).
    const auto filter = imfphd::make_filter(kind, scenario.model);
    const imfphd::EstimateHistory estimates = imfphd::run_filter(*filter, run.measurements);
    const imfphd::RunMetrics metrics = imfphd::evaluate_run(run.truth, estimates);
    std::cout << imfphd::filter_name(kind) << ": mean OSPA " << metrics.mean.ospa << '\n';
    if (!(metrics.mean.ospa < 20.0)) return 1;
  }
  return 0;
}
