#include "cli.hpp"

#include <exception>
#include <iostream>

#include "commands.hpp"
#include "imfphd/core/error.hpp"

namespace imfphd::cli {

int run(int argc, char** argv) {
  CLI::App app{"imfphd: multi-target tracking under non-Gaussian measurement noise (IMF-GM-PHD and baselines)"};
  app.set_version_flag("--version", "imfphd 0.1.0");
  app.require_subcommand(1);
  add_scenario_command(app);
  add_simulate_command(app);
  add_track_command(app);
  add_eval_command(app);
  add_fit_noise_command(app);
  add_run_command(app);
  add_bench_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const ParseError& e) {
    std::cerr << "imfphd: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "imfphd: error: " << e.what() << '\n';
    return 1;
  }
  return 0;
}

}  // namespace imfphd::cli
