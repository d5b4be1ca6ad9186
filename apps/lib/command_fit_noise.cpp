#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "imfphd/core/error.hpp"
#include "imfphd/io/samples_csv.hpp"
#include "imfphd/io/scenario_toml.hpp"
#include "imfphd/noise/mixture_fit.hpp"
#include "option_checks.hpp"
#include "run_report.hpp"

namespace imfphd::cli {

namespace {
struct FitNoiseOptions {
  std::string samples;
  std::size_t components = 0;
  std::size_t max_components = 4;
  bool zero_mean = false;
  std::uint64_t seed = 1;
};
}  // namespace

void add_fit_noise_command(CLI::App& app) {
  auto opts = std::make_shared<FitNoiseOptions>();
  auto* cmd = app.add_subcommand("fit-noise",
                                 "Fit a Gaussian mixture to noise samples (EM, BIC) and print it as TOML");
  cmd->add_option("FILE", opts->samples, "Samples CSV: one column per measurement axis")
      ->required()
      ->check(non_empty_path());
  auto* fixed = cmd->add_option("--components", opts->components, "Number of components L")
                    ->check(integer_in(1, kMaxComponents));
  cmd->add_option("--max-components", opts->max_components, "Largest L tried when BIC chooses")
      ->capture_default_str()
      ->check(integer_in(1, kMaxComponents))
      ->excludes(fixed);
  cmd->add_flag("--zero-mean", opts->zero_mean, "Fix every component's mean at zero");
  cmd->add_option("--seed", opts->seed, "Seed of the k-means++ initialisation")
      ->capture_default_str()
      ->check(integer_in(0, kMaxUint64));
  cmd->callback([opts] {
    const Matrix samples = read_samples_csv(opts->samples);
    MixtureFitOptions fit_options;
    if (opts->components > 0) fit_options.components = opts->components;
    fit_options.max_components = opts->max_components;
    fit_options.zero_mean = opts->zero_mean;
    fit_options.seed = opts->seed;
    const MixtureFit fit = [&] {
      try {
        return fit_mixture(samples, fit_options);
      } catch (const InvalidArgument& e) {  // about the samples, so it names their file
        throw InvalidArgument(opts->samples + ": " + e.what());
      }
    }();
    std::cout << std::setprecision(10) << "# fitted to " << samples.rows() << " samples of dimension "
              << samples.cols() << " from " << opts->samples << "\n"
              << "# components " << fit.mixture.size() << ", log-likelihood " << fit.log_likelihood
              << ", BIC " << fit.bic << (fit.converged ? "" : " (EM did not converge)") << "\n";
    write_bic_lines(std::cout, fit);
    std::cout << noise_mixture_to_toml(fit.mixture);
  });
}

}  // namespace imfphd::cli
