// An outside project tracking its own recorded data with the installed imfphd package: the world
// model from a scenario file, the sensor's noise mixture fitted to its calibration samples, the
// scans from a measurement file, and the estimates written to a file.
//
//   track_own_data SCENARIO.toml MEAS.csv EST.csv [NOISE_SAMPLES.csv]
//
// Without NOISE_SAMPLES the filter uses the noise the scenario file gives it (its [noise_fit]
// section: the true mixture under oracle, otherwise a fit to draws of it).
#include <exception>
#include <imfphd/filters/phd_filter.hpp>
#include <imfphd/io/estimates_csv.hpp>
#include <imfphd/io/measurements_csv.hpp>
#include <imfphd/io/samples_csv.hpp>
#include <imfphd/io/scenario_toml.hpp>
#include <imfphd/noise/filter_noise.hpp>
#include <imfphd/noise/mixture_fit.hpp>
#include <iostream>

int main(int argc, char** argv) {
  if (argc < 4 || argc > 5) {
    std::cerr << "usage: track_own_data SCENARIO.toml MEAS.csv EST.csv [NOISE_SAMPLES.csv]\n";
    return 2;
  }
  try {
    const imfphd::Scenario scenario = imfphd::read_scenario_toml(argv[1]);
    imfphd::TrackingModel model = scenario.model;
    if (argc == 5) {
      // One row per sample, one column per measurement axis: the residuals z - H x of the sensor
      // observing known positions. The number of components is chosen by BIC.
      imfphd::MixtureFitOptions options;
      options.max_components = 4;
      const imfphd::MixtureFit fit = imfphd::fit_mixture(imfphd::read_samples_csv(argv[4]), options);
      std::cout << "noise: " << fit.mixture.size() << " components fitted (BIC " << fit.bic << ")\n";
      model.measurement.noise = fit.mixture;
    } else {
      model.measurement.noise = imfphd::filter_noise_mixture(scenario);
    }
    const auto filter = imfphd::make_filter(imfphd::FilterKind::kImfGmPhd, model);
    const imfphd::MeasurementHistory scans = imfphd::read_measurements_csv(argv[2], scenario.scans);
    const imfphd::EstimateHistory estimates = imfphd::run_filter(*filter, scans);
    imfphd::write_estimates_csv(argv[3], estimates);
    std::size_t count = 0;
    for (const auto& scan : estimates.scans) count += scan.size();
    std::cout << scans.scan_count() << " scans tracked, " << count << " estimates written to " << argv[3]
              << '\n';
  } catch (const std::exception& e) {  // a malformed file is named, with the line and column
    std::cerr << "track_own_data: " << e.what() << '\n';
    return 1;
  }
  return 0;
}
