#pragma once
// Runs the built imfphd binary in tests: exit status, stdout and stderr of one invocation.
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace imfphd::testing {

struct CliResult {
  int status = -1;
  std::string out;
  std::string err;
};

inline std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// A fresh, empty scratch folder under the system temp directory.
inline std::filesystem::path scratch_dir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("imfphd-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// The binary under test: IMFPHD_CLI_PATH, or $IMFPHD_TEST_CLI when set (to run the CLI tests
// against another build, for example one from before a fix).
inline std::string cli_path() {
  const char* other = std::getenv("IMFPHD_TEST_CLI");
  return other != nullptr && *other != '\0' ? std::string(other) : std::string(IMFPHD_CLI_PATH);
}

// Runs `imfphd args` with stdout and stderr kept in scratch; from the folder `cwd` when one is given,
// with the environment's settings `env` ("NAME=value ...", as the shell reads them) when given.
inline CliResult run_cli(const std::string& args, const std::filesystem::path& scratch,
                         const std::filesystem::path& cwd = {}, const std::string& env = {}) {
  const auto out = scratch / "stdout.txt", err = scratch / "stderr.txt";
  const std::string command = (cwd.empty() ? "" : "cd '" + cwd.string() + "' && ") + env +
                              (env.empty() ? "" : " ") + "'" + cli_path() + "' " + args + " </dev/null >" +
                              out.string() + " 2>" + err.string();
  const int raw = std::system(command.c_str());
  CliResult r;
  r.status = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

inline void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

}  // namespace imfphd::testing
