#pragma once
// The figures of a sweep, drawn with gnuplot from data (.dat) and scripts (.gp) written beside them.
// One key: ospa, gospa, cardinality_error and ms_per_scan, each metric's mean against the key with a
// line per filter (a logarithmic x axis when the values are positive and span more than a factor of
// 20). Two keys: `best`, the filter with the least mean OSPA at each point of the grid, and
// relative_<filter>, each filter's mean OSPA divided by the reference's at each point: the
// reference is mixture-gmphd when it ran (and has no map of its own), else the best filter there.
#include <string>
#include <vector>

#include "figures.hpp"
#include "imfphd/experiment/sweep.hpp"

namespace imfphd::cli {

// The figures of the completed points (see the top of this file).
FigureFiles sweep_figures(const SweepGrid& grid, const SweepResult& sweep);

// Every file name sweep_figures can give for this grid and these entries, images included.
std::vector<std::string> sweep_figure_file_names(const SweepGrid& grid,
                                                 const std::vector<std::string>& entries);

// The filter with the least mean OSPA at a point (the first of equals), as the maps and the
// summaries name the best filter.
const FilterSummary& best_by_ospa(const ExperimentResult& result);

// The filter the relative maps divide by: "mixture-gmphd" when it is one of the entries, else ""
// (the best filter at each point).
std::string relative_reference(const std::vector<std::string>& entries);

}  // namespace imfphd::cli
