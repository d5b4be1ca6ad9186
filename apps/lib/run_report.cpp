#include "run_report.hpp"

#include <cmath>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/csv.hpp"
#include "imfphd/io/estimates_csv.hpp"
#include "imfphd/io/measurements_csv.hpp"
#include "imfphd/io/scenario_toml.hpp"
#include "imfphd/io/truth_csv.hpp"

namespace imfphd::cli {
namespace {

using nlohmann::ordered_json;

// Four significant digits for the tables people read.
std::string readable(double v) {
  if (std::isnan(v)) return "n/a";
  std::ostringstream out;
  out << std::setprecision(4) << v;
  return out.str();
}

ordered_json json_vector(const Vector& v) {
  ordered_json out = ordered_json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

ordered_json json_matrix(const Matrix& M) {
  ordered_json out = ordered_json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) out.push_back(json_vector(M.row(i).transpose()));
  return out;
}

// NaN (the oracle's log-likelihood) becomes null, which JSON can hold.
ordered_json json_number(double v) {
  return std::isfinite(v) ? ordered_json(v) : ordered_json(nullptr);
}

ordered_json json_mixture(const MixtureFit& fit, const NoiseFitConfig& config) {
  ordered_json out;
  out["oracle"] = config.oracle;
  out["samples"] = config.oracle ? 0 : config.samples;
  out["log_likelihood"] = json_number(fit.log_likelihood);
  out["bic"] = json_number(fit.bic);
  out["iterations"] = fit.iterations;
  out["converged"] = fit.converged;
  ordered_json bic = ordered_json::array();
  for (const auto& [L, value] : fit.bic_by_components)
    bic.push_back({{"components", L}, {"bic", json_number(value)}});
  out["bic_by_components"] = bic;
  ordered_json components = ordered_json::array();
  for (const auto& c : fit.mixture.components)
    components.push_back({{"w", c.weight}, {"mu", json_vector(c.mean)}, {"R", json_matrix(c.covariance)}});
  out["components"] = components;
  return out;
}

ordered_json json_metrics(const ScanMetrics& m) {
  return {{"ospa", m.ospa},
          {"ospa_loc", m.ospa_localisation},
          {"ospa_card", m.ospa_cardinality},
          {"gospa", m.gospa},
          {"gospa_loc", m.gospa_localisation},
          {"gospa_missed", m.gospa_missed},
          {"gospa_false", m.gospa_false},
          {"card_true", m.true_cardinality},
          {"card_est", m.estimated_cardinality}};
}

}  // namespace

std::string per_scan_csv(const FilterSummary& summary) {
  std::string text = "k";
  for (const char* name : {"ospa", "ospa_loc", "ospa_card", "gospa", "gospa_loc", "gospa_missed",
                           "gospa_false", "card_true", "card_est", "card_error"})
    text += std::string(",") + name + "_mean," + name + "_std";
  text += '\n';
  for (const ScanSummary& s : summary.scans) {
    append_number(text, static_cast<std::int64_t>(s.k));
    const auto pair = [&text](double mean, double std_dev) {
      text += ',';
      append_number(text, mean);
      text += ',';
      append_number(text, std_dev);
    };
    pair(s.mean.ospa, s.std_dev.ospa);
    pair(s.mean.ospa_localisation, s.std_dev.ospa_localisation);
    pair(s.mean.ospa_cardinality, s.std_dev.ospa_cardinality);
    pair(s.mean.gospa, s.std_dev.gospa);
    pair(s.mean.gospa_localisation, s.std_dev.gospa_localisation);
    pair(s.mean.gospa_missed, s.std_dev.gospa_missed);
    pair(s.mean.gospa_false, s.std_dev.gospa_false);
    pair(s.mean.true_cardinality, s.std_dev.true_cardinality);
    pair(s.mean.estimated_cardinality, s.std_dev.estimated_cardinality);
    pair(s.cardinality_error_mean, s.cardinality_error_std);
    text += '\n';
  }
  return text;
}

std::string fitted_noise_toml(const MixtureFit& fit, const NoiseFitConfig& config) {
  std::ostringstream out;
  out << std::setprecision(10);
  if (config.oracle) {
    out << "# The filters' noise mixture: the true one (noise_fit.oracle = true).\n";
  } else {
    out << "# The filters' noise mixture, fitted by EM to " << config.samples
        << " samples of the true noise (noise_fit.seed = " << config.seed << ").\n";
    out << "# components " << fit.mixture.size() << ", log-likelihood " << fit.log_likelihood << ", BIC "
        << fit.bic << ", " << fit.iterations << " EM iterations"
        << (fit.converged ? "" : " (EM did not converge)") << "\n";
    for (const auto& [L, bic] : fit.bic_by_components)
      out << "# BIC with " << L << " components: " << bic << "\n";
  }
  out << "\n" << noise_mixture_to_toml(fit.mixture);
  return out.str();
}

std::string summary_json(const Scenario& scenario, const ExperimentResult& result,
                         const std::string& scenario_source) {
  ordered_json out;
  out["scenario"] = {{"name", scenario.name}, {"source", scenario_source}, {"scans", scenario.scans}};
  out["runs_requested"] = result.runs_requested;
  out["runs"] = result.runs_completed;
  out["interrupted"] = result.cancelled;
  out["seed"] = result.seed;
  out["metric"] = {{"c", result.metrics.c}, {"p", result.metrics.p}};
  out["noise"] = json_mixture(result.noise_fit, scenario.noise_fit);
  ordered_json filters = ordered_json::array();
  for (const FilterSummary& f : result.filters) {
    ordered_json entry;
    entry["filter"] = f.name;
    if (f.smc_particles > 0) entry["smc_particles"] = f.smc_particles;
    entry["mean_ospa"] = f.mean.ospa;
    entry["mean_gospa"] = f.mean.gospa;
    entry["mean_cardinality_error"] = f.cardinality_error;
    entry["mean"] = json_metrics(f.mean);
    entry["per_scan"] = f.name + "/per_scan.csv";
    filters.push_back(entry);
  }
  out["filters"] = filters;
  return out.dump(2) + "\n";
}

std::string run_info_json(const ExperimentResult& result, const RunContext& context) {
  ordered_json out;
  out["threads"] = context.threads;
  out["wall_seconds"] = context.wall_seconds;
  out["runs"] = result.runs_completed;
  out["interrupted"] = result.cancelled;
  out["figures"] = context.figures;
  if (!context.figures) out["figures_note"] = context.figures_note;
  ordered_json timing = ordered_json::array();
  for (const FilterSummary& f : result.filters)
    timing.push_back({{"filter", f.name}, {"ms_per_scan", f.ms_per_scan}});
  out["timing"] = timing;
  return out.dump(2) + "\n";
}

std::string summary_markdown(const Scenario& scenario, const ExperimentResult& result,
                             const RunContext& context) {
  std::ostringstream out;
  out << "# imfphd run: " << scenario.name << "\n\n";
  if (result.cancelled)
    out << "**INTERRUPTED: these results cover only the " << result.runs_completed << " of "
        << result.runs_requested << " requested runs that completed.**\n\n";
  out << "- scenario: `" << context.scenario_source << "` (" << scenario.name << ", " << scenario.scans
      << " scans)\n";
  out << "- Monte Carlo runs: " << result.runs_completed << " (seed " << result.seed << ")\n";
  out << "- metrics: OSPA and GOSPA (alpha = 2) on positions, c = " << readable(result.metrics.c)
      << ", p = " << readable(result.metrics.p) << "; means over all scans and runs\n";
  out << "- " << context.threads << " threads, " << std::fixed << std::setprecision(1) << context.wall_seconds
      << " s wall time\n"
      << std::defaultfloat << "\n";

  out << "| filter | mean OSPA | OSPA loc. | OSPA card. | mean GOSPA | mean cardinality error | ms per scan "
         "|\n";
  out << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (const FilterSummary& f : result.filters)
    out << "| " << f.name << " | " << readable(f.mean.ospa) << " | "
        << readable(f.mean.ospa_localisation) << " | " << readable(f.mean.ospa_cardinality) << " | "
        << readable(f.mean.gospa) << " | " << readable(f.cardinality_error) << " | "
        << readable(f.ms_per_scan) << " |\n";
  out << "\nCardinality error is the mean of |estimated - true| number of targets. Time per scan is the "
         "filter's predict, update, reduce and extract, averaged over scans and runs.\n";

  const MixtureFit& fit = result.noise_fit;
  out << "\n## Noise mixture used by the filters\n\n";
  if (scenario.noise_fit.oracle)
    out << "The true mixture (oracle).\n\n";
  else
    out << "Fitted by EM to " << scenario.noise_fit.samples
        << " samples of the true noise: " << fit.mixture.size() << " components, log-likelihood "
        << readable(fit.log_likelihood) << ", BIC " << readable(fit.bic)
        << (fit.converged ? "" : " (EM did not converge)") << ". Exact values: `fitted_noise.toml`.\n\n";
  out << "| l | weight | mean | covariance |\n|---:|---:|---|---|\n";
  std::size_t l = 1;
  for (const auto& c : fit.mixture.components) {
    std::string mean;
    for (Eigen::Index i = 0; i < c.mean.size(); ++i) mean += (i > 0 ? ", " : "") + readable(c.mean[i]);
    std::string cov;
    for (Eigen::Index i = 0; i < c.covariance.rows(); ++i) {
      cov += i > 0 ? "; " : "";
      for (Eigen::Index j = 0; j < c.covariance.cols(); ++j)
        cov += (j > 0 ? ", " : "") + readable(c.covariance(i, j));
    }
    out << "| " << l++ << " | " << readable(c.weight) << " | (" << mean << ") | [" << cov << "] |\n";
  }

  out << "\n## Figures\n\n";
  if (context.figures) {
    out << "![OSPA per scan](figures/ospa.png)\n\n"
        << "Also `figures/trajectories`, `figures/estimates`, `figures/cardinality` (.png and .svg); "
           "re-render with "
           "`cd figures && gnuplot ospa.gp`.\n";
  } else {
    out << "Not drawn: " << context.figures_note << "\n";
  }
  return out.str();
}

void write_run_data(const std::filesystem::path& dir, const ExperimentResult& result,
                    const Scenario& scenario) {
  namespace fs = std::filesystem;
  fs::create_directories(dir);
  for (const FilterSummary& f : result.filters) {
    fs::create_directories(dir / f.name);
    write_file_atomically(dir / f.name / "per_scan.csv", per_scan_csv(f));
  }
  write_file_atomically(dir / "fitted_noise.toml", fitted_noise_toml(result.noise_fit, scenario.noise_fit));
  std::string timing = "filter,ms_per_scan\n";
  for (const FilterSummary& f : result.filters) {
    timing += f.name;
    timing += ',';
    append_number(timing, f.ms_per_scan);
    timing += '\n';
  }
  write_file_atomically(dir / "timing.csv", timing);
  const fs::path first = dir / "first_run";
  fs::create_directories(first);
  write_truth_csv(first / "truth.csv", result.first_run.truth);
  write_measurements_csv(first / "meas.csv", result.first_run.measurements);
  for (const FilterSummary& f : result.filters) {
    fs::create_directories(first / f.name);
    write_estimates_csv(first / f.name / "est.csv", f.first_run_estimates);
  }
}

void write_run_summaries(const std::filesystem::path& dir, const Scenario& scenario,
                         const ExperimentResult& result, const RunContext& context) {
  write_file_atomically(dir / "run_info.json", run_info_json(result, context));
  write_file_atomically(dir / "summary.json", summary_json(scenario, result, context.scenario_source));
  write_file_atomically(dir / "summary.md", summary_markdown(scenario, result, context));
}

}  // namespace imfphd::cli
