#include "figures.hpp"

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <stdexcept>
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

// Fixed axes for a position figure that would have no point to draw (gnuplot cannot autoscale
// nothing and fails): the measurements' extent when there are any, else the unit square. Empty
// when the figure has points of its own.
std::string ranges_when_empty(bool has_points, const MeasurementHistory& measurements) {
  if (has_points) return "";
  double lo[2] = {0.0, 0.0}, hi[2] = {1.0, 1.0};
  bool any = false;
  for (int k = 1; k <= measurements.scan_count(); ++k) {
    const MeasurementSet& Z = measurements.at(k);
    for (Eigen::Index j = 0; j < Z.cols() && Z.rows() >= 2; ++j)
      for (int a = 0; a < 2; ++a) {
        lo[a] = any ? std::min(lo[a], Z(a, j)) : Z(a, j);
        hi[a] = any ? std::max(hi[a], Z(a, j)) : Z(a, j);
      }
    any = any || (Z.rows() >= 2 && Z.cols() > 0);
  }
  std::ostringstream out;
  out << std::setprecision(9);
  for (int a = 0; a < 2; ++a) {
    const double margin = hi[a] > lo[a] ? 0.0 : 1.0;  // a single point still needs a range
    out << "set " << (a == 0 ? "x" : "y") << "range [" << lo[a] - margin << ":" << hi[a] + margin << "]\n";
  }
  return out.str();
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

}  // namespace

std::string filter_colour(std::size_t i) {
  return kColours[i % (sizeof kColours / sizeof kColours[0])];
}

namespace {

// A fresh folder under the system's temporary directory, removed with everything in it.
class ScratchFolder {
 public:
  ScratchFolder() {
    std::error_code ec;
    const fs::path temporary = fs::temp_directory_path(ec);  // TMPDIR, when it names a folder
    if (ec)
      throw std::runtime_error("no temporary folder for gnuplot's scratch files (" + ec.message() +
                               "; TMPDIR names none?)");
    std::string pattern = (temporary / "imfphd-figures-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr)
      throw std::runtime_error("cannot create a scratch folder for the figures in " + temporary.string() +
                               " (" + std::strerror(errno) + ")");
    path_ = pattern;
  }
  ~ScratchFolder() {
    std::error_code ignored;
    fs::remove_all(path_, ignored);
  }
  ScratchFolder(const ScratchFolder&) = delete;
  ScratchFolder& operator=(const ScratchFolder&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

std::string read_all(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

// Up to `count` non-empty lines of `text`, joined by " / ".
std::string first_lines(const std::string& text, std::size_t count) {
  std::istringstream lines(text);
  std::string out;
  for (std::string line; count > 0 && std::getline(lines, line);) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    out += (out.empty() ? "" : " / ") + line;
    --count;
  }
  return out;
}

// The lines of gnuplot's messages that are not warnings (its errors, and the command they point at).
std::string errors_of(const std::string& text) {
  std::istringstream lines(text);
  std::string out;
  for (std::string line; std::getline(lines, line);)
    if (line.find("warning:") == std::string::npos && line.find("Warning:") == std::string::npos)
      out += line + "\n";
  return out;
}

// The tradeoff figure's x axis (ms per scan): logarithmic when every time is positive, with a range
// of a factor 2 either side when all times are equal (gnuplot cannot autoscale a single x value).
std::string tradeoff_x_axis(const ExperimentResult& result) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const FilterSummary& f : result.filters) {
    lo = std::min(lo, f.ms_per_scan);
    hi = std::max(hi, f.ms_per_scan);
  }
  if (!(lo > 0.0) || !std::isfinite(hi)) return "set offsets graph 0.1, graph 0.1, 0, 0\n";
  if (hi <= lo * (1.0 + 1e-9)) {
    std::ostringstream out;
    out << std::setprecision(9) << "set logscale x\nset xrange [" << lo / 2.0 << ":" << hi * 2.0 << "]\n";
    return out.str();
  }
  return "set logscale x\nset offsets graph 0.1, graph 0.1, 0, 0\n";
}

// Runs `program args...` with `dir` as its working directory and its standard error going to
// `err`; returns its exit status (-1 when it could not be started or died from a signal).
int run_in(const fs::path& dir, const fs::path& program, const std::vector<std::string>& args,
           const fs::path& err) {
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
    const int log = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
    ::dup2(log >= 0 ? log : null, STDERR_FILENO);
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
    // Absolute, since the program is started from a scratch folder (a PATH entry may be relative).
    if (fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0) {
      const fs::path absolute = fs::absolute(candidate, ec);
      if (!ec) return absolute;
    }
  }
  return std::nullopt;
}

FigureFiles experiment_figures(const ExperimentResult& result) {
  FigureFiles figures;
  const auto add = [&figures](const std::string& name, std::string content) {
    figures.files.emplace_back(name, std::move(content));
  };
  add("truth.dat", truth_dat(result.first_run.truth));
  add("meas.dat", measurements_dat(result.first_run.measurements));
  add("ospa.dat", per_scan_dat(result, false));
  add("cardinality.dat", per_scan_dat(result, true));
  bool any_truth = false, any_measurement = false;
  for (int k = 1; k <= result.first_run.truth.scan_count(); ++k)
    any_truth = any_truth || !result.first_run.truth.at(k).empty();
  for (int k = 1; k <= result.first_run.measurements.scan_count(); ++k)
    any_measurement = any_measurement || result.first_run.measurements.at(k).cols() > 0;

  const std::string truth_plot =
      "'truth.dat' using 2:3 with lines lw 2 lc rgb \"black\" title \"true trajectories\", "
      "'truth.dat' every ::0::0 using 2:3 with points pt 7 ps 1.2 lc rgb \"black\" "
      "title \"birth\"";
  add("trajectories.gp",
      gnuplot_script("trajectories", "true trajectories with the measurements of the first run",
                     "set title \"True trajectories and the measurements of run 1\"\n"
                     "set xlabel \"x\"\nset ylabel \"y\"\nset size ratio -1\n" +
                         ranges_when_empty(any_truth || any_measurement, result.first_run.measurements) +
                         "plot 'meas.dat' using 2:3 with points pt 7 ps 0.3 lc rgb \"#9e9e9e\" title "
                         "\"measurements\", " +
                         truth_plot + "\n"));

  figures.names = {"trajectories"};
  if (!result.filters.empty()) {
    // The paper's figure shows IMF-GM-PHD; fall back to the first filter when it did not run.
    const FilterSummary* shown = &result.filters.front();
    for (const FilterSummary& f : result.filters)
      if (f.kind == FilterKind::kImfGmPhd) shown = &f;
    const std::string name = shown->name.empty() ? std::string(filter_name(shown->kind)) : shown->name;
    add("estimates.dat", estimates_dat(shown->first_run_estimates, shown->kind));
    bool any_estimate = false;
    for (int k = 1; k <= shown->first_run_estimates.scan_count(); ++k)
      any_estimate = any_estimate || !shown->first_run_estimates.at(k).empty();
    add("estimates.gp",
        gnuplot_script("estimates", name + " position estimates over the truth (first run)",
                       "set title \"" + name +
                           " position estimates, run 1\"\n"
                           "set xlabel \"x\"\nset ylabel \"y\"\nset size ratio -1\n" +
                           ranges_when_empty(any_truth || any_estimate, result.first_run.measurements) +
                           "plot " + truth_plot +
                           ", 'estimates.dat' using 2:3 with points pt 6 ps 0.9 lc rgb \"" +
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
    add("ospa.gp", gnuplot_script("ospa", "mean OSPA per scan for every filter", ospa + "\n"));
    add("cardinality.gp",
        gnuplot_script("cardinality", "mean cardinality per scan, true and estimated", card + "\n"));
    figures.names.insert(figures.names.end(), {"estimates", "ospa", "cardinality"});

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
    add("tradeoff.dat", tradeoff);
    bool any_particles = false;
    for (const FilterSummary& f : result.filters)
      any_particles = any_particles || f.kind == FilterKind::kSmcPhd;
    std::string plot = "set title \"Accuracy against cost over " + std::to_string(result.runs_completed) +
                       " runs\"\nset xlabel \"ms per scan\"\nset ylabel \"mean OSPA\"\n" +
                       tradeoff_x_axis(result) +
                       "set yrange [0:*]\n"
                       "plot 'tradeoff.dat' index 0 using 1:2 with points pt 7 ps 1.5 lc rgb \"#1b9e77\" "
                       "title \"Gaussian-mixture filters\", "
                       // Labels above and below by turns: two filters of about the same cost and
                       // accuracy (IMF and the exact mixture filter, say) would print one over the other.
                       "'' index 0 every 2::0 using 1:2:3 with labels offset 0,1 notitle, "
                       "'' index 0 every 2::1 using 1:2:3 with labels offset 0,-1 notitle";
    if (any_particles)
      plot +=
          ", '' index 1 using 1:2 with linespoints lw 2 pt 5 lc rgb \"#d95f02\" title \"smc-phd\", "
          "'' index 1 using 1:2:3 with labels offset 0,-1 notitle";
    add("tradeoff.gp", gnuplot_script("tradeoff", "accuracy (mean OSPA) against time per scan", plot + "\n"));
    figures.names.push_back("tradeoff");
  }
  return figures;
}

std::vector<std::string> experiment_figure_file_names() {
  std::vector<std::string> names = {"truth.dat",       "meas.dat",      "ospa.dat",
                                    "cardinality.dat", "estimates.dat", "tradeoff.dat"};
  for (const char* figure : {"trajectories", "estimates", "ospa", "cardinality", "tradeoff"})
    for (const char* extension : {".gp", ".png", ".svg"}) names.push_back(figure + std::string(extension));
  return names;
}

FigureOutcome render_figures(const FigureFiles& figures) {
  FigureOutcome outcome;
  const auto gnuplot = find_program("gnuplot");
  if (!gnuplot) {
    outcome.note = "gnuplot was not found on PATH (install gnuplot-nox); the data and scripts are written";
    return outcome;
  }
  // The figures come after the work: a scratch folder that cannot be made or written costs them,
  // not the data and scripts, which are written all the same.
  std::optional<ScratchFolder> scratch_folder;
  try {
    scratch_folder.emplace();
    for (const auto& [name, content] : figures.files) {
      std::ofstream out(scratch_folder->path() / name, std::ios::binary);
      out << content;
      if (!out.flush()) throw std::runtime_error("cannot write " + (scratch_folder->path() / name).string());
    }
  } catch (const std::exception& e) {
    outcome.note = std::string(e.what()) + "; the data and scripts are written";
    return outcome;
  }
  const ScratchFolder& scratch = *scratch_folder;
  const fs::path log = scratch.path() / "gnuplot.err";
  std::vector<std::string> failed;
  for (const std::string& name : figures.names) {
    const int status = run_in(scratch.path(), *gnuplot, {name + ".gp"}, log);
    std::error_code ec;
    if (status != 0 || !fs::is_regular_file(scratch.path() / (name + ".png"), ec) ||
        !fs::is_regular_file(scratch.path() / (name + ".svg"), ec)) {
      // One figure that cannot be drawn does not cost the others theirs; the note tells of the
      // first failure, with gnuplot's error (its warnings only when it gave no error line).
      if (failed.empty()) {
        const std::string text = read_all(log);
        std::string messages = first_lines(errors_of(text), 3);
        if (messages.empty()) messages = first_lines(text, 3);
        outcome.note = "gnuplot failed on " + name + ".gp";
        if (!messages.empty()) outcome.note += ": " + messages;
      }
      failed.push_back(name);
      continue;
    }
    for (const char* extension : {".png", ".svg"})
      outcome.images.emplace_back(name + extension, read_all(scratch.path() / (name + extension)));
  }
  if (failed.size() > 1) {
    outcome.note += " (not drawn:";
    for (const std::string& name : failed) outcome.note += " " + name;
    outcome.note += ")";
  }
  outcome.drawn = failed.empty();
  return outcome;
}

void stage_figures(StagedFiles& files, const fs::path& dir, const FigureFiles& figures,
                   const FigureOutcome& outcome) {
  for (const auto& [name, content] : figures.files) files.stage(dir / name, content);
  for (const auto& [name, content] : outcome.images) files.stage(dir / name, content);
}

FigureOutcome draw_figures(const FigureFiles& figures, bool no_figures) {
  FigureOutcome drawn;
  if (no_figures) {
    drawn.note = "--no-figures was given; the data and scripts are in figures/";
    return drawn;
  }
  drawn = render_figures(figures);
  if (!drawn.drawn)
    std::cerr << "imfphd: " << (drawn.images.empty() ? "figures skipped: " : "some figures not drawn: ")
              << drawn.note << '\n';
  return drawn;
}

}  // namespace imfphd::cli
