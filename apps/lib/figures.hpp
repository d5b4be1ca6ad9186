#pragma once
// The paper's figures drawn with gnuplot: (a) true trajectories with one run's measurements,
// (b) a filter's position estimates (IMF-GM-PHD when it ran) over the truth, (c) mean OSPA per scan
// of every filter, (d) mean cardinality per scan, true and estimated. Data (.dat) and scripts (.gp)
// are written side by side so that `gnuplot NAME.gp` in that folder re-renders NAME.png and NAME.svg.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "imfphd/experiment/monte_carlo.hpp"

namespace imfphd::cli {

struct FigureOutcome {
  bool drawn = false;  // every PNG and SVG was rendered
  std::string note;    // what went wrong when not
};

// The executable `name` found on PATH, if any.
std::optional<std::filesystem::path> find_program(const std::string& name);

// A gnuplot script that renders `name`.png then `name`.svg from `body` (the plot commands); the
// variable `outbase` may be set with -e to render under another name.
std::string gnuplot_script(const std::string& name, const std::string& what, const std::string& body);

// Renders dir/NAME.gp for every name with gnuplot (if on PATH), into temporary images renamed into place.
FigureOutcome render_figures(const std::filesystem::path& dir, const std::vector<std::string>& names);

// Writes the data and scripts into dir (always), then, when `render` is set, renders each figure with
// gnuplot if it is on PATH. Images are rendered to temporary names and renamed into place, so none
// is half-written.
FigureOutcome write_figures(const std::filesystem::path& dir, const ExperimentResult& result,
                            bool render = true);

}  // namespace imfphd::cli
