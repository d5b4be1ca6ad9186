#include "run_report.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iterator>
#include <nlohmann/json.hpp>
#include <sstream>

#include "figures.hpp"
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

void write_bic_lines(std::ostream& out, const MixtureFit& fit) {
  for (std::size_t e = 0; e < fit.bic_by_components.size(); ++e) {
    const auto& [L, bic] = fit.bic_by_components[e];
    out << "# BIC with " << counted(L, "component") << ": " << bic;
    const std::size_t kept = e < fit.kept_by_components.size() ? fit.kept_by_components[e] : L;
    if (kept < L) out << " (the fit kept " << kept << ": the others lost their support)";
    out << "\n";
  }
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
    write_bic_lines(out, fit);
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
  // What this run wrote: the next run into the folder removes those of these it does not rewrite.
  out["files"] = context.files;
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
  out << "- " << counted(context.threads, "thread") << ", " << std::fixed << std::setprecision(1)
      << context.wall_seconds << " s wall time\n"
      << std::defaultfloat << "\n";

  out << "| filter | mean OSPA | OSPA loc. | OSPA card. | mean GOSPA | mean cardinality error | ms per scan "
         "|\n";
  out << "|---|---:|---:|---:|---:|---:|---:|\n";
  for (const FilterSummary& f : result.filters)
    out << "| " << f.name << " | " << readable(f.mean.ospa) << " | " << readable(f.mean.ospa_localisation)
        << " | " << readable(f.mean.ospa_cardinality) << " | " << readable(f.mean.gospa) << " | "
        << readable(f.cardinality_error) << " | " << readable(f.ms_per_scan) << " |\n";
  out << "\nCardinality error is the mean of |estimated - true| number of targets. Time per scan is the "
         "filter's predict, update, reduce and extract, averaged over scans and runs.\n";

  const MixtureFit& fit = result.noise_fit;
  out << "\n## Noise mixture used by the filters\n\n";
  if (scenario.noise_fit.oracle)
    out << "The true mixture (oracle).\n\n";
  else
    out << "Fitted by EM to " << scenario.noise_fit.samples
        << " samples of the true noise: " << counted(fit.mixture.size(), "component") << ", log-likelihood "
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
    out << "Not all drawn: " << context.figures_note << "\n";
  }
  return out.str();
}

std::vector<std::filesystem::path> run_output_files(const std::filesystem::path& dir,
                                                    const std::vector<std::string>& filter_names) {
  std::vector<std::filesystem::path> paths;
  for (const char* name : {"summary.md", "summary.json", "run_info.json", "timing.csv", "fitted_noise.toml"})
    paths.push_back(dir / name);
  paths.push_back(dir / "first_run" / "truth.csv");
  paths.push_back(dir / "first_run" / "meas.csv");
  for (const std::string& name : filter_names) {
    paths.push_back(dir / name / "per_scan.csv");
    paths.push_back(dir / "first_run" / name / "est.csv");
  }
  for (const std::string& name : experiment_figure_file_names()) paths.push_back(dir / "figures" / name);
  return paths;
}

void stage_run_data(StagedFiles& files, const std::filesystem::path& dir, const ExperimentResult& result,
                    const Scenario& scenario) {
  for (const FilterSummary& f : result.filters) files.stage(dir / f.name / "per_scan.csv", per_scan_csv(f));
  files.stage(dir / "fitted_noise.toml", fitted_noise_toml(result.noise_fit, scenario.noise_fit));
  std::string timing = "filter,ms_per_scan\n";
  for (const FilterSummary& f : result.filters) {
    timing += f.name;
    timing += ',';
    append_number(timing, f.ms_per_scan);
    timing += '\n';
  }
  files.stage(dir / "timing.csv", timing);
  const std::filesystem::path first = dir / "first_run";
  files.stage(first / "truth.csv", [&](std::ostream& out) { write_truth_csv(out, result.first_run.truth); });
  files.stage(first / "meas.csv",
              [&](std::ostream& out) { write_measurements_csv(out, result.first_run.measurements); });
  for (const FilterSummary& f : result.filters)
    files.stage(first / f.name / "est.csv",
                [&](std::ostream& out) { write_estimates_csv(out, f.first_run_estimates); });
}

void stage_run_summaries(StagedFiles& files, const std::filesystem::path& dir, const Scenario& scenario,
                         const ExperimentResult& result, RunContext& context) {
  context.files.clear();
  for (const std::filesystem::path& target : files.targets())
    context.files.push_back(target.lexically_relative(dir).generic_string());
  for (const char* name : {"run_info.json", "summary.json", "summary.md"}) context.files.emplace_back(name);
  files.stage(dir / "run_info.json", run_info_json(result, context));
  files.stage(dir / "summary.json", summary_json(scenario, result, context.scenario_source));
  files.stage(dir / "summary.md", summary_markdown(scenario, result, context));
}

bool is_run_file_name(const std::string& name) {
  const std::filesystem::path p(name);
  if (name.empty() || p.is_absolute() || p.lexically_normal().generic_string() != name) return false;
  std::vector<std::string> parts;
  for (const auto& part : p) parts.push_back(part.string());
  for (const std::string& part : parts)
    if (part.empty() || part == "." || part == ".." || part.starts_with(".")) return false;
  const std::string& file = parts.back();
  if (parts.size() == 1)
    return file == "summary.md" || file == "summary.json" || file == "run_info.json" ||
           file == "timing.csv" || file == "fitted_noise.toml";
  if (parts.size() == 2 && parts[0] == "figures") {
    const std::string extension = p.extension().string();
    return extension == ".dat" || extension == ".gp" || extension == ".png" || extension == ".svg";
  }
  if (parts.size() == 2 && parts[0] == "first_run") return file == "truth.csv" || file == "meas.csv";
  if (parts.size() == 2) return file == "per_scan.csv";
  return parts.size() == 3 && parts[0] == "first_run" && file == "est.csv";
}

std::vector<std::string> previous_run_files(const std::filesystem::path& dir) {
  std::vector<std::string> names;
  std::ifstream in(dir / "run_info.json", std::ios::binary);
  if (!in) return names;
  const ordered_json info = ordered_json::parse(in, nullptr, false);
  if (info.is_discarded() || !info.is_object() || !info.contains("files") || !info["files"].is_array())
    return names;
  for (const auto& entry : info["files"])
    if (entry.is_string() && is_run_file_name(entry.get<std::string>()))
      names.push_back(entry.get<std::string>());
  return names;
}

std::vector<std::string> remove_stale_run_files(const std::filesystem::path& dir,
                                                const std::vector<std::string>& previous,
                                                const std::vector<std::string>& current,
                                                const std::filesystem::path& input) {
  namespace fs = std::filesystem;
  std::vector<std::string> failed;
  std::vector<fs::path> folders;
  for (const std::string& name : previous) {
    if (std::find(current.begin(), current.end(), name) != current.end()) continue;
    const fs::path path = dir / name;
    std::error_code ec;
    if (!fs::is_regular_file(fs::symlink_status(path, ec))) continue;
    // Through real folders only: a link put in place of a filter's folder would lead outside.
    bool inside = true;
    for (fs::path folder = fs::path(name).parent_path(); inside && !folder.empty();
         folder = folder.parent_path())
      inside = fs::is_directory(fs::symlink_status(dir / folder, ec));
    if (!inside) continue;
    if (!input.empty() && fs::equivalent(path, input, ec)) continue;
    if (!fs::remove(path, ec) && ec) failed.push_back(path.string() + " (" + ec.message() + ")");
    for (fs::path folder = fs::path(name).parent_path(); !folder.empty(); folder = folder.parent_path())
      if (std::find(folders.begin(), folders.end(), folder) == folders.end()) folders.push_back(folder);
  }
  // Deepest first; fs::remove leaves a folder that still holds anything.
  std::sort(folders.begin(), folders.end(), [](const fs::path& a, const fs::path& b) {
    return std::distance(a.begin(), a.end()) > std::distance(b.begin(), b.end());
  });
  for (const fs::path& folder : folders) {
    std::error_code ec;
    if (fs::is_directory(fs::symlink_status(dir / folder, ec))) fs::remove(dir / folder, ec);
  }
  return failed;
}

}  // namespace imfphd::cli
