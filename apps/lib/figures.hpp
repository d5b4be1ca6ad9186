#pragma once
// The paper's figures drawn with gnuplot: (a) true trajectories with one run's measurements,
// (b) a filter's position estimates (IMF-GM-PHD when it ran) over the truth, (c) mean OSPA per scan
// of every filter, (d) mean cardinality per scan, true and estimated. Data (.dat) and scripts (.gp)
// are written side by side so that `gnuplot NAME.gp` in that folder re-renders NAME.png and NAME.svg.
#include <filesystem>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "imfphd/experiment/monte_carlo.hpp"
#include "imfphd/io/atomic_file.hpp"

namespace imfphd::cli {

// Data files and gnuplot scripts by file name, and the figures to draw from them: NAME.gp renders
// NAME.png and NAME.svg.
struct FigureFiles {
  std::vector<std::pair<std::string, std::string>> files;  // file name, content
  std::vector<std::string> names;
};

struct FigureOutcome {
  bool drawn = false;  // every PNG and SVG was rendered
  std::string note;    // what went wrong when not (with gnuplot's own messages when it failed)
  std::vector<std::pair<std::string, std::string>> images;  // file name, content: the figures drawn
};

// The executable `name` found on PATH, if any.
std::optional<std::filesystem::path> find_program(const std::string& name);

// A gnuplot script that renders `name`.png then `name`.svg from `body` (the plot commands); the
// variable `outbase` may be set with -e to render under another name.
std::string gnuplot_script(const std::string& name, const std::string& what, const std::string& body);

// The colour of the i-th filter of a figure ("#1b9e77"), the same in every figure.
std::string filter_colour(std::size_t i);

// The paper's figures of an experiment (see the top of this file), and the tradeoff figure: mean
// OSPA against time per scan.
FigureFiles experiment_figures(const ExperimentResult& result);

// Every file name experiment_figures can give, images included (to check an output folder before
// the experiment runs).
std::vector<std::string> experiment_figure_file_names();

// Renders every figure with gnuplot (if on PATH) in a scratch folder of its own, which it removes;
// gnuplot's messages are kept for the note and shown only when it fails. Writes nothing else.
FigureOutcome render_figures(const FigureFiles& figures);

// render_figures, or nothing when `no_figures` (--no-figures) is set; says on stderr why figures
// were not drawn when gnuplot could not draw them.
FigureOutcome draw_figures(const FigureFiles& figures, bool no_figures);

// Stages the data, the scripts and the rendered images in `dir`.
void stage_figures(StagedFiles& files, const std::filesystem::path& dir, const FigureFiles& figures,
                   const FigureOutcome& outcome);

}  // namespace imfphd::cli
