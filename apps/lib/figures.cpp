#include "figures.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstdlib>
#include <map>
#include <iomanip>
#include <sstream>
#include <vector>

#include "imfphd/io/atomic_file.hpp"
#include "imfphd/io/csv.hpp"

namespace imfphd::cli {
namespace fs = std::filesystem;

namespace {

void append_row(std::string& text, std::initializer_list<double> values) {
  bool first = true;
  for (const double v : values) {
    if (!first) text += ' ';
    append_number(text, v);
    first = false;
  }
  text += '\n';
}

// Blocks of "k px py" per target, separated by blank lines (gnuplot breaks the line there).
std::string truth_dat(const Truth& truth) {
  std::map<int, std::vector<std::array<double, 3>>> tracks;
  for (int k = 1; k <= truth.scan_count(); ++k)
    for (const TargetState& t : truth.at(k)) tracks[t.id].push_back({static_cast<double>(k), t.x[0], t.x[2]});
  std::string text = "# true trajectories, one block per target: k px py\n";
  for (const auto& [id, points] : tracks) {
    text += "# target " + std::to_string(id) + "\n";
    for (const auto& p : points) append_row(text, {p[0], p[1], p[2]});
    text += "\n\n";
  }
  return text;
}

std::string measurements_dat(const MeasurementHistory& measurements) {
  std::string text = "# measurements of the first run (clutter included): k x y\n";
  for (int k = 1; k <= measurements.scan_count(); ++k) {
    const MeasurementSet& Z = measurements.at(k);
    for (Eigen::Index j = 0; j < Z.cols(); ++j) append_row(text, {static_cast<double>(k), Z(0, j), Z(1, j)});
  }
  return text;
}

std::string estimates_dat(const EstimateHistory& estimates, FilterKind kind) {
  std::string text = "# " + std::string(filter_name(kind)) + " estimates of the first run: k px py label\n";
  for (int k = 1; k <= estimates.scan_count(); ++k)
    for (const TargetEstimate& e : estimates.at(k))
      append_row(text, {static_cast<double>(k), e.x[0], e.x[2], static_cast<double>(e.label)});
  return text;
}

// k, then one column per filter (and `true` first for the cardinality).
std::string per_scan_dat(const ExperimentResult& result, bool cardinality) {
  std::string text = "# k";
  if (cardinality) text += " true";
  for (const FilterSummary& f : result.filters) text += ' ' + f.name;
  text += cardinality ? "  (mean cardinality over runs)\n" : "  (mean OSPA over runs)\n";
  const std::size_t K = result.filters.empty() ? 0 : result.filters.front().scans.size();
  for (std::size_t i = 0; i < K; ++i) {
    append_number(text, static_cast<std::int64_t>(i + 1));
    if (cardinality) {
      text += ' ';
      append_number(text, result.filters.front().scans[i].mean.true_cardinality);
    }
    for (const FilterSummary& f : result.filters) {
      text += ' ';
      append_number(text, cardinality ? f.scans[i].mean.estimated_cardinality : f.scans[i].mean.ospa);
    }
    text += '\n';
  }
  return text;
}

}  // namespace

std::string gnuplot_script(const std::string& name, const std::string& what, const std::string& body) {
  std::ostringstream out;
  out << "# imfphd: " << what << ".\n"
      << "# Re-render in this folder with `gnuplot " << name << ".gp` (writes " << name << ".png and " << name
      << ".svg).\n"
      << "if (!exists(\"outbase\")) outbase = \"" << name << "\"\n"
      << "if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) {\n"
      << "  set terminal pngcairo size 960,640 enhanced font \"sans,11\"\n"
      << "} else {\n"
      << "  set terminal png size 960,640\n"
      << "}\n"
      << "set output outbase.\".png\"\n"
      << "set grid lc rgb \"#dddddd\"\n"
      << "set key outside right top box opaque width 2\n"
      << body << "set terminal svg size 960,640 enhanced font \"sans,11\" background rgb \"white\"\n"
      << "set output outbase.\".svg\"\n"
      << "replot\n"
      << "unset output\n";
  return out.str();
}

namespace {

std::string short_number(double v) {
  std::ostringstream out;
  out << v;
  return out.str();
}

const char* kColours[] = {"#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02", "#a6761d"};

std::string filter_colour(std::size_t i) {
  return kColours[i % (sizeof kColours / sizeof kColours[0])];
}

// Runs `program args...` with `dir` as its working directory; returns its exit status (-1 when it
// could not be started or died from a signal).
int run_in(const fs::path& dir, const fs::path& program, const std::vector<std::string>& args) {
  std::vector<std::string> storage;
  storage.push_back(program.string());
  storage.insert(storage.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& s : storage) argv.push_back(s.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid < 0) return -1;
  if (pid == 0) {
    const int null = ::open("/dev/null", O_RDWR);
    if (null >= 0) {
      ::dup2(null, STDIN_FILENO);
      ::dup2(null, STDOUT_FILENO);
    }
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return -1;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace

std::optional<fs::path> find_program(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (path == nullptr) return std::nullopt;
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;
    const fs::path candidate = fs::path(dir) / name;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) return candidate;
  }
  return std::nullopt;
}

FigureOutcome write_figures(const fs::path& dir, const ExperimentResult& result, bool render) {
  fs::create_directories(dir);
  write_file_atomically(dir / "truth.dat", truth_dat(result.first_run.truth));
  write_file_atomically(dir / "meas.dat", measurements_dat(result.first_run.measurements));
  write_file_atomically(dir / "ospa.dat", per_scan_dat(result, false));
  write_file_atomically(dir / "cardinality.dat", per_scan_dat(result, true));

  const std::string truth_plot =
      "'truth.dat' using 2:3 with lines lw 2 lc rgb \"black\" title \"true trajectories\", "
      "'truth.dat' every ::0::0 using 2:3 with points pt 7 ps 1.2 lc rgb \"black\" "
      "title \"birth\"";
  write_file_atomically(
      dir / "trajectories.gp",
      gnuplot_script("trajectories", "true trajectories with the measurements of the first run",
             "set title \"True trajectories and the measurements of run 1\"\n"
             "set xlabel \"x\"\nset ylabel \"y\"\nset size ratio -1\n"
             "plot 'meas.dat' using 2:3 with points pt 7 ps 0.3 lc rgb \"#9e9e9e\" title \"measurements\", " +
                 truth_plot + "\n"));

  std::vector<std::string> names = {"trajectories"};
  if (!result.filters.empty()) {
    // The paper's figure shows IMF-GM-PHD; fall back to the first filter when it did not run.
    const FilterSummary* shown = &result.filters.front();
    for (const FilterSummary& f : result.filters)
      if (f.kind == FilterKind::kImfGmPhd) shown = &f;
    const std::string name(filter_name(shown->kind));
    write_file_atomically(dir / "estimates.dat", estimates_dat(shown->first_run_estimates, shown->kind));
    write_file_atomically(
        dir / "estimates.gp",
        gnuplot_script("estimates", name + " position estimates over the truth (first run)",
               "set title \"" + name +
                   " position estimates, run 1\"\n"
                   "set xlabel \"x\"\nset ylabel \"y\"\nset size ratio -1\n"
                   "plot " +
                   truth_plot + ", 'estimates.dat' using 2:3 with points pt 6 ps 0.9 lc rgb \"" +
                   filter_colour(0) + "\" title \"" + name + " estimates\"\n"));
    std::string ospa = "set title \"Mean OSPA per scan over " + std::to_string(result.runs_completed) +
                       " runs (c = " + short_number(result.metrics.c) +
                       ", p = " + short_number(result.metrics.p) +
                       ")\"\n"
                       "set xlabel \"scan k\"\nset ylabel \"OSPA\"\nset yrange [0:*]\nplot ";
    std::string card = "set title \"Mean cardinality per scan over " + std::to_string(result.runs_completed) +
                       " runs\"\nset xlabel \"scan k\"\nset ylabel \"number of targets\"\nset yrange [0:*]\n"
                       "plot 'cardinality.dat' using 1:2 with steps lw 3 lc rgb \"black\" title \"true\"";
    for (std::size_t i = 0; i < result.filters.size(); ++i) {
      const std::string& fname = result.filters[i].name;
      const std::string style =
          " with lines lw 2 lc rgb \"" + filter_colour(i) + "\" title \"" + fname + "\"";
      ospa += (i > 0 ? ", " : "") + std::string("'ospa.dat' using 1:") + std::to_string(i + 2) + style;
      card += ", 'cardinality.dat' using 1:" + std::to_string(i + 3) + style;
    }
    write_file_atomically(dir / "ospa.gp",
                          gnuplot_script("ospa", "mean OSPA per scan for every filter", ospa + "\n"));
    write_file_atomically(
        dir / "cardinality.gp",
        gnuplot_script("cardinality", "mean cardinality per scan, true and estimated", card + "\n"));
    names.insert(names.end(), {"estimates", "ospa", "cardinality"});

    // Accuracy against cost: the paper's argument in one picture. Block 0: the Gaussian-mixture
    // filters (points); block 1: smc-phd at each particle count (a line through the sweep).
    std::string tradeoff = "# mean OSPA against ms per scan; index 0: GM filters, index 1: smc-phd\n";
    for (const bool particles : {false, true}) {
      for (const FilterSummary& f : result.filters)
        if ((f.kind == FilterKind::kSmcPhd) == particles) {
          std::ostringstream row;
          row << std::setprecision(9) << f.ms_per_scan << ' ' << f.mean.ospa << " \"" << f.name << "\"\n";
          tradeoff += row.str();
        }
      tradeoff += "\n\n";
    }
    write_file_atomically(dir / "tradeoff.dat", tradeoff);
    bool any_particles = false;
    for (const FilterSummary& f : result.filters) any_particles = any_particles || f.kind == FilterKind::kSmcPhd;
    std::string plot = "set title \"Accuracy against cost over " + std::to_string(result.runs_completed) +
                       " runs\"\nset xlabel \"ms per scan\"\nset ylabel \"mean OSPA\"\n"
                       "set logscale x\nset yrange [0:*]\nset offsets graph 0.1, graph 0.1, 0, 0\n"
                       "plot 'tradeoff.dat' index 0 using 1:2 with points pt 7 ps 1.5 lc rgb \"#1b9e77\" "
                       "title \"Gaussian-mixture filters\", "
                       "'' index 0 using 1:2:3 with labels offset 0,1 notitle";
    if (any_particles)
      plot += ", '' index 1 using 1:2 with linespoints lw 2 pt 5 lc rgb \"#d95f02\" title \"smc-phd\", "
              "'' index 1 using 1:2:3 with labels offset 0,-1 notitle";
    write_file_atomically(dir / "tradeoff.gp",
                          gnuplot_script("tradeoff", "accuracy (mean OSPA) against time per scan", plot + "\n"));
    names.push_back("tradeoff");
  }

  if (!render) return {false, "rendering was not asked for; the data and scripts are in " + dir.string()};
  return render_figures(dir, names);
}

FigureOutcome render_figures(const fs::path& dir, const std::vector<std::string>& names) {
  FigureOutcome outcome;
  const auto gnuplot = find_program("gnuplot");
  if (!gnuplot) {
    outcome.note = "gnuplot was not found on PATH (install gnuplot-nox); the scripts are in " + dir.string();
    return outcome;
  }
  for (const std::string& name : names) {
    const std::string temp = "." + name + ".tmp";
    const int status = run_in(dir, *gnuplot, {"-e", "outbase='" + temp + "'", name + ".gp"});
    std::error_code ec;
    if (status != 0 || !fs::is_regular_file(dir / (temp + ".png"), ec) ||
        !fs::is_regular_file(dir / (temp + ".svg"), ec)) {
      fs::remove(dir / (temp + ".png"), ec);
      fs::remove(dir / (temp + ".svg"), ec);
      outcome.note = "gnuplot failed on " + (dir / (name + ".gp")).string();
      return outcome;
    }
    fs::rename(dir / (temp + ".png"), dir / (name + ".png"));
    fs::rename(dir / (temp + ".svg"), dir / (name + ".svg"));
  }
  outcome.drawn = true;
  return outcome;
}

}  // namespace imfphd::cli
