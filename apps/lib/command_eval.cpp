#include <algorithm>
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
#include "option_checks.hpp"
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
  auto* cmd =
      app.add_subcommand("eval", "Score estimates against truth: OSPA and GOSPA per scan and their means");
  cmd->add_option("--truth", opts->truth, "Truth (truth.csv: k,id,px,vx,py,vy)")
      ->required()
      ->check(non_empty_path());
  cmd->add_option("--est", opts->est, "Estimates (est.csv; only k,px,py are needed)")
      ->required()
      ->check(non_empty_path());
  add_metric_options(*cmd, opts->c, opts->p);
  cmd->add_option("--out", opts->out,
                  "Per-scan metrics CSV, columns k,ospa,ospa_loc,ospa_card,gospa,gospa_loc,gospa_missed,"
                  "gospa_false,card_true,card_est (default: next to --est, named <est>.metrics.csv)")
      ->check(non_empty_path());
  auto* scans = cmd->add_option("--scans", opts->scans, "Number of scans K (default: the scenario's)")
                    ->check(integer_in(1, kMaxScans));
  auto* scenario_option =
      cmd->add_option("--scenario", opts->scenario, "Scenario giving K when --scans is not set")
          ->capture_default_str()
          ->check(non_empty_path())
          ->excludes(scans);
  cmd->callback([opts, scenario_option] {
    check_metric_options(opts->c, opts->p);
    std::filesystem::path out = opts->out;
    if (out.empty()) {
      // A pipe (`--est <(...)`, /dev/stdin) has no folder of its own to write next to.
      std::error_code ec;
      if (std::filesystem::exists(opts->est, ec) && !std::filesystem::is_regular_file(opts->est, ec))
        throw CLI::ValidationError("--out",
                                   "needed: --est '" + opts->est +
                                       "' is not a regular file, so there is no <est>.metrics.csv to "
                                       "write next to it");
      out = std::filesystem::path(opts->est).replace_extension(".metrics.csv");
    }
    check_output_file_option(opts->out.empty() ? "the default output" : "--out", out);
    reject_same_file(opts->out.empty() ? "the default output" : "--out", out, "--truth", opts->truth);
    reject_same_file(opts->out.empty() ? "the default output" : "--out", out, "--est", opts->est);
    if (opts->scans == 0)
      reject_same_file(opts->out.empty() ? "the default output" : "--out", out, "--scenario",
                       scenario_file(opts->scenario));
    // Only K is read from the scenario, so any state and measurement size will do.
    const int K =
        opts->scans > 0 ? opts->scans : load_scenario(opts->scenario, "--scenario", ScenarioShape{}).scans;
    const std::string origin = opts->scans > 0
                                   ? "--scans"
                                   : scans_origin("--scenario", opts->scenario, scenario_option->count() > 0);
    const Truth truth = reading_scans_of(origin, [&] { return read_truth_csv(opts->truth, K); });
    const EstimateHistory estimates =
        reading_scans_of(origin, [&] { return read_estimates_csv(opts->est, K); });
    MetricParameters params;
    params.c = opts->c;
    params.p = opts->p;
    // K from the default scenario while both files end well before it: the empty scans after
    // their end score 0 and dilute the means, so say where K came from.
    if (opts->scans == 0 && !scenario_option->count()) {
      int last = 0;
      for (int k = 1; k <= truth.scan_count(); ++k)
        if (!truth.at(k).empty()) last = std::max(last, k);
      for (int k = 1; k <= estimates.scan_count(); ++k)
        if (!estimates.at(k).empty()) last = std::max(last, k);
      if (last < K)
        std::cerr << "note: scoring K = " << K << " scans, the default scenario's (--scans or --scenario "
                  << "sets K); the files' last scan with a target or an estimate is " << last << "\n";
    }
    const RunMetrics metrics = evaluate_run(truth, estimates, params);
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
