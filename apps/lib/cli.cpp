#include "cli.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include "commands.hpp"
#include "imfphd/core/error.hpp"

namespace imfphd::cli {

namespace {

constexpr int kUsageError = 2;

std::string command_names(const CLI::App& app) {
  std::string names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return names;
}

// CLI11 reports a missing, unknown or misspelt command as "A subcommand is required"; this names
// the token instead. Walks down the commands that take a command (imfphd, imfphd scenario) and
// returns the message for the first token that names none, or "" when the command line is fine.
std::string command_error(const CLI::App& app, const std::vector<std::string>& args) {
  const CLI::App* current = &app;
  std::string path = "imfphd";
  for (std::size_t i = 0;; ++i) {
    const auto subcommands = current->get_subcommands([](const CLI::App*) { return true; });
    if (subcommands.empty()) return {};
    const std::string list = "; commands: " + command_names(*current) + " (see " + path + " --help)";
    if (i == args.size()) return "a command is required" + list;
    const std::string& token = args[i];
    if (token == "--help" || token == "-h" || (current == &app && token == "--version")) return {};
    if (token.starts_with("-")) return "unknown option '" + token + "' before the command" + list;
    const CLI::App* next = nullptr;
    for (const CLI::App* sub : subcommands)
      if (sub->check_name(token)) next = sub;
    if (next == nullptr) return "unknown command '" + token + "'" + list;
    current = next;
    path += " " + token;
  }
}

// A command's results on standard output (track without --out, scenario show, fit-noise) are
// flushed here, so that a full disk, a file size limit or a closed stdout is an error and not
// a silently cut file with status 0.
int flush_standard_output() {
  errno = 0;
  std::cout.flush();
  if (std::cout && std::fflush(stdout) == 0) return 0;
  const int error = errno;
  std::cerr << "imfphd: error: cannot write standard output"
            << (error != 0 ? " (" + std::string(std::strerror(error)) + ")" : std::string())
            << "; what it holds is incomplete\n";
  return 1;
}

}  // namespace

int run(int argc, char** argv) {
  CLI::App app{
      "imfphd: multi-target tracking under non-Gaussian measurement noise (IMF-GM-PHD and baselines)"};
  // Set before the commands are added: they inherit it.
  app.failure_message([](const CLI::App*, const CLI::Error& e) {
    return "imfphd: error: " + std::string(e.what()) + "\nRun with --help for more information.\n";
  });
  app.set_version_flag("--version", "imfphd 0.1.0");
  app.require_subcommand(1);
  add_scenario_command(app);
  add_simulate_command(app);
  add_track_command(app);
  add_eval_command(app);
  add_fit_noise_command(app);
  add_run_command(app);
  add_sweep_command(app);
  add_bench_command(app);

  // `imfphd help [COMMAND...]` is `imfphd [COMMAND...] --help`.
  std::vector<std::string> args(argv + 1, argv + argc);
  if (!args.empty() && args.front() == "help") {
    args.erase(args.begin());
    args.push_back("--help");
  }
  if (const std::string error = command_error(app, args); !error.empty()) {
    std::cerr << "imfphd: error: " << error << '\n';
    return kUsageError;
  }
  std::vector<char*> arguments{argv[0]};
  for (std::string& a : args) arguments.push_back(a.data());
  try {
    app.parse(static_cast<int>(arguments.size()), arguments.data());
  } catch (const CLI::ParseError& e) {
    const int status = app.exit(e);
    // CLI::RuntimeError carries a command's own status (130 when interrupted); help and version 0.
    if (status == 0) return flush_standard_output();
    return e.get_name() == "RuntimeError" ? status : kUsageError;
  } catch (const ParseError& e) {
    std::cerr << "imfphd: error: " << e.what() << '\n';
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "imfphd: error: " << e.what() << '\n';
    return 1;
  }
  return flush_standard_output();
}

}  // namespace imfphd::cli
