#include <filesystem>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "commands.hpp"
#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/estimates_csv.hpp"
#include "imfphd/io/truth_csv.hpp"
#include "imfphd/metrics/run_metrics.hpp"
#include "metrics_csv.hpp"
#include "scenario_source.hpp"

namespace imfphd::cli {

namespace {
struct EvalOptions {
  std::string truth;
  std::string est;
  double c = 20.0;
  double p = 1.0;
  std::string out;
  std::string scenario = "paper";
  int scans = 0;
};
}  // namespace

void add_eval_command(CLI::App& app) {
  auto opts = std::make_shared<EvalOptions>();
  auto* cmd = app.add_subcommand("eval", "Score estimates against truth: OSPA and GOSPA per scan and their means");
  cmd->add_option("--truth", opts->truth, "Truth (truth.csv: k,id,px,vx,py,vy)")->required();
  cmd->add_option("--est", opts->est, "Estimates (est.csv; only k,px,py are needed)")->required();
  cmd->add_option("--c", opts->c, "OSPA/GOSPA cut-off c")->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--p", opts->p, "OSPA/GOSPA order p (>= 1)")->capture_default_str()->check(CLI::Range(1.0, 1e6));
  cmd->add_option("--out", opts->out, "Per-scan metrics CSV (default: next to --est, named <est>.metrics.csv)");
  auto* scans = cmd->add_option("--scans", opts->scans, "Number of scans K (default: the scenario's)")
                    ->check(CLI::PositiveNumber);
  cmd->add_option("--scenario", opts->scenario, "Scenario giving K when --scans is not set")
      ->capture_default_str()
      ->excludes(scans);
  cmd->callback([opts] {
    const int K = opts->scans > 0 ? opts->scans : load_scenario(opts->scenario).scans;
    const Truth truth = read_truth_csv(opts->truth, K);
    const EstimateHistory estimates = read_estimates_csv(opts->est, K);
    MetricParameters params;
    params.c = opts->c;
    params.p = opts->p;
    const RunMetrics metrics = evaluate_run(truth, estimates, params);
    std::filesystem::path out = opts->out;
    if (out.empty()) out = std::filesystem::path(opts->est).replace_extension(".metrics.csv");
    write_file_atomically(out, [&](std::ostream& os) { write_scan_metrics_csv(os, metrics); });
    std::cout << std::setprecision(6) << "scans " << K << "  c " << opts->c << "  p " << opts->p << '\n'
              << "mean OSPA  " << metrics.mean.ospa << "  (localisation " << metrics.mean.ospa_localisation
              << ", cardinality " << metrics.mean.ospa_cardinality << ")\n"
              << "mean GOSPA " << metrics.mean.gospa << "  (localisation " << metrics.mean.gospa_localisation
              << ", missed " << metrics.mean.gospa_missed << ", false " << metrics.mean.gospa_false << ")\n"
              << "mean cardinality: true " << metrics.mean.true_cardinality << ", estimated "
              << metrics.mean.estimated_cardinality << '\n'
              << "per-scan values: " << out.string() << '\n';
  });
}

}  // namespace imfphd::cli
