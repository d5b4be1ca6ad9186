#pragma once
// Editing a scenario by the dotted names of its file (docs/sweep.md "Keys"): `clutter.rate`,
// `measurement.p_D`, `scans`, `noise[2].w` (a 1-based index into the [[noise]] tables, in the file's
// order), `clutter.region.upper[1]` (an entry of a vector), and the scale of a number, vector or
// matrix written with a trailing '*': `noise[2].R*` multiplies R, whether the file has R or R_diag.
// An edit goes through the scenario format: the scenario is written (scenario_to_toml), the value
// set in that document and the document read back (parse_scenario_toml), so an edited scenario is
// checked exactly as a scenario file is.
#include <string>
#include <vector>

#include "imfphd/sim/scenario.hpp"

namespace imfphd {

// `key` set to `value`, or, for a key ending in '*', multiplied by it.
struct ScenarioAssignment {
  std::string key;
  double value = 0.0;
};

struct EditedScenario {
  Scenario scenario;
  // What changed besides the keys named: setting a noise weight rescales the other weights in
  // proportion, so that they still sum to 1.
  std::vector<std::string> notes;
};

// "KEY=VALUE" as messages and notes name an assignment (the value in its shortest form).
std::string assignment_text(const ScenarioAssignment& assignment);

// The value `key` names in the document of `scenario`, resolved: the path of the document's own
// key, with every index, ending in '*' for a scale ("noise[2].R_diag*" for "noise[2].R*" when the
// file holds R_diag). Two keys name the same value when their resolved forms are equal, and one
// value inside another when one is a prefix of the other (`noise[2].R_diag*`, `noise[2].R_diag[1]`).
// Throws InvalidArgument for a key that is not written as the syntax says, one the document does not
// have (with the keys of the table where it stops), or one that names no number (a string, a
// boolean, a table; a vector or matrix without '*').
std::string resolve_scenario_key(const Scenario& scenario, const std::string& key);

// Applies the assignments in order. Integer keys (scans, counts, ids) take only integral values;
// setting noise[i].w to v in [0, 1] scales the other noise weights by (1 - v) / (their sum), and
// is an error when that is impossible (v outside [0, 1], or the others all 0 while v < 1). Throws
// InvalidArgument "KEY=VALUE: message" naming the assignment: a resolve_scenario_key error, or
// what the scenario format refuses in the edited document (`clutter.rate=-1: clutter.rate must be
// >= 0, got -1.0`), without the generated text's line and column. Fields the file format does not
// hold (model.execution) are kept from `base`.
EditedScenario edit_scenario(const Scenario& base, const std::vector<ScenarioAssignment>& assignments);

}  // namespace imfphd
