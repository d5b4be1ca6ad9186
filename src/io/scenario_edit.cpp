#include "imfphd/io/scenario_edit.hpp"

#include <toml++/toml.h>

#include <cctype>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <optional>
#include <sstream>

#include "imfphd/core/error.hpp"
#include "imfphd/io/scenario_toml.hpp"

namespace imfphd {
namespace {

// Integers above 2^53 are not all doubles, so a value meant for an integer key stops there.
constexpr double kLargestExactInteger = 9007199254740992.0;

// One dotted part of a key: a name and its 1-based indices ("noise[2]", "F[1][2]").
struct KeyPart {
  std::string name;
  std::vector<std::size_t> indices;
};

struct Key {
  std::vector<KeyPart> parts;
  bool scale = false;  // written with a trailing '*'
};

[[noreturn]] void fail(const std::string& key, const std::string& message) {
  throw InvalidArgument("'" + key + "': " + message);
}

bool is_name_char(char c) {
  return std::isalnum(static_cast<unsigned char>(c)) != 0 || c == '_';
}

// name ('[' index ']')* ('.' name ('[' index ']')*)* '*'?, with names of letters, digits and '_'.
Key parse_key(const std::string& text) {
  const std::string syntax =
      "a key is written as in the scenario file, dotted, with 1-based indices: clutter.rate, noise[2].w, "
      "clutter.region.upper[1], noise[2].R* (a scale)";
  Key key;
  std::string_view rest = text;
  if (!rest.empty() && rest.back() == '*') {
    key.scale = true;
    rest.remove_suffix(1);
  }
  if (rest.empty()) fail(text, "no key given; " + syntax);
  for (;;) {
    KeyPart part;
    std::size_t n = 0;
    while (n < rest.size() && is_name_char(rest[n])) ++n;
    if (n == 0) fail(text, "not a key; " + syntax);
    part.name = std::string(rest.substr(0, n));
    rest.remove_prefix(n);
    while (!rest.empty() && rest.front() == '[') {
      const std::size_t close = rest.find(']');
      const std::string_view digits = rest.substr(1, close == std::string_view::npos ? 0 : close - 1);
      if (close == std::string_view::npos || digits.empty() ||
          digits.find_first_not_of("0123456789") != std::string_view::npos || digits.size() > 9)
        fail(text, "an index is a number in brackets, from 1: noise[2]");
      const std::size_t index = std::stoul(std::string(digits));
      if (index == 0) fail(text, "indices count from 1: " + part.name + "[1] is the first entry");
      part.indices.push_back(index);
      rest.remove_prefix(close + 1);
    }
    key.parts.push_back(std::move(part));
    if (rest.empty()) break;
    if (rest.front() != '.') fail(text, "not a key; " + syntax);
    rest.remove_prefix(1);
  }
  return key;
}

std::string describe(const toml::node& node) {
  if (node.is_integer()) return "an integer";
  if (node.is_floating_point()) return "a number";
  if (node.is_string()) return "a string";
  if (node.is_boolean()) return "a boolean";
  if (node.is_table()) return "a table";
  if (const auto* a = node.as_array()) {
    if (a->empty()) return "an empty array";
    if (a->is_array_of_tables()) return "an array of tables";
    if (a->get(0)->is_array()) return "a matrix";
    return "a vector";
  }
  return "a value that cannot be varied";
}

// The keys of a table, for the hint: arrays of tables with their index range.
std::string keys_of(const toml::table& table) {
  std::string out;
  for (const auto& [name, node] : table) {
    out += out.empty() ? "" : ", ";
    out += std::string(name.str());
    if (const auto* a = node.as_array(); a != nullptr && !a->empty() && a->is_array_of_tables())
      out += a->size() == 1 ? "[1]" : "[1.." + std::to_string(a->size()) + "]";
  }
  return out;
}

// The node a key names in the document, with its resolved path.
struct Target {
  toml::node* node = nullptr;
  std::string path;
  std::optional<std::size_t> noise_weight;  // 0-based component when the key is noise[i].w
};

Target find(toml::table& document, const Key& key, const std::string& text) {
  Target target;
  toml::node* node = &document;
  for (std::size_t p = 0; p < key.parts.size(); ++p) {
    const KeyPart& part = key.parts[p];
    toml::table* table = node->as_table();
    if (table == nullptr)
      fail(text, target.path + " is " + describe(*node) + ", which has no key '" + part.name + "'");
    std::string name = part.name;
    toml::node* next = table->get(name);
    // A scale of a covariance: R* multiplies R or R_diag, whichever the file has.
    if (next == nullptr && key.scale && part.indices.empty() && p + 1 == key.parts.size()) {
      const std::string diag = "_diag";
      const bool is_diag = name.size() > diag.size() && name.ends_with(diag);
      const std::string alias = is_diag ? name.substr(0, name.size() - diag.size()) : name + diag;
      if (toml::node* other = table->get(alias)) {
        next = other;
        name = alias;
      }
    }
    const std::string where = target.path.empty() ? std::string("the scenario") : target.path;
    if (next == nullptr)
      throw InvalidArgument("unknown key '" + text + "' (" + where + " has: " + keys_of(*table) + ")");
    target.path += (target.path.empty() ? "" : ".") + name;
    node = next;
    for (const std::size_t index : part.indices) {
      if (toml::array* array = node->as_array()) {
        if (index > array->size())
          fail(text, target.path + " has " + std::to_string(array->size()) +
                         (array->size() == 1 ? " entry" : " entries") + ", so no [" + std::to_string(index) +
                         "]");
        node = array->get(index - 1);
        target.path += "[" + std::to_string(index) + "]";
      } else if (node->is_table() && index == 1) {
        // A single table where an array of them may stand ([clutter.region]) is its entry [1].
      } else {
        fail(text, target.path + " is " + describe(*node) + ", which has no entries to index");
      }
    }
  }
  if (key.parts.size() == 2 && key.parts[0].name == "noise" && key.parts[0].indices.size() == 1 &&
      key.parts[1].name == "w" && key.parts[1].indices.empty())
    target.noise_weight = key.parts[0].indices[0] - 1;
  target.node = node;
  return target;
}

// True when `node` is a number, or arrays of numbers only (a vector, a matrix).
bool numbers_only(const toml::node& node) {
  if (node.is_integer() || node.is_floating_point()) return true;
  const auto* array = node.as_array();
  if (array == nullptr || array->empty()) return false;
  for (const toml::node& element : *array)
    if (!numbers_only(element)) return false;
  return true;
}

void check_target(const Key& key, const Target& target, const std::string& text) {
  const toml::node& node = *target.node;
  if (key.scale) {
    if (!numbers_only(node))
      fail(text, target.path + " is " + describe(node) + "; only a number, vector or matrix can be scaled");
    return;
  }
  if (node.is_integer() || node.is_floating_point()) return;
  const std::string what = describe(node);
  if (what == "a vector" || what == "a matrix")
    fail(text, target.path + " is " + what + ": scale it with " + target.path +
                   "*=FACTOR, or set one entry, " + target.path + (what == "a vector" ? "[1]" : "[1][1]"));
  if (const auto* table = node.as_table())
    fail(text, target.path + " is a table; name one of its keys (" + keys_of(*table) + ")");
  if (what == "an array of tables")
    fail(text, target.path + " is an array of tables; name a key of one, " + target.path + "[1]." + "KEY");
  fail(text, target.path + " is " + what + "; only numbers can be varied");
}

double number_of(const toml::node& node) {
  if (const auto* i = node.as_integer()) return static_cast<double>(i->get());
  return node.as_floating_point()->get();
}

// Stores `v` in a number node, as an integer where the document has one.
void store(toml::node& node, double v, const std::string& label, const std::string& path) {
  if (auto* i = node.as_integer()) {
    if (std::floor(v) != v)
      throw InvalidArgument(label + ": " + path + " is an integer, got " + format_number(v));
    if (std::abs(v) > kLargestExactInteger)
      throw InvalidArgument(label + ": " + path + " is an integer, and " + format_number(v) +
                            " is beyond the integers a value can give (up to 2^53)");
    i->get() = static_cast<std::int64_t>(v);
  } else {
    node.as_floating_point()->get() = v;
  }
}

void scale(toml::node& node, double factor, const std::string& label, const std::string& path) {
  if (auto* array = node.as_array()) {
    for (toml::node& element : *array) scale(element, factor, label, path);
    return;
  }
  store(node, number_of(node) * factor, label, path);
}

std::string readable(double v) {
  std::ostringstream out;
  out << std::setprecision(6) << v;
  return out.str();
}

// Scales the noise weights other than `changed` so that all still sum to 1; returns the note.
std::string rescale_noise_weights(toml::table& document, std::size_t changed, const std::string& label) {
  toml::array& noise = *document.get("noise")->as_array();
  const auto weight = [&noise](std::size_t j) -> toml::node& { return *noise.get(j)->as_table()->get("w"); };
  const std::string name = "noise[" + std::to_string(changed + 1) + "].w";
  const double v = number_of(weight(changed));
  if (!(v >= 0.0 && v <= 1.0))
    throw InvalidArgument(label + ": " + name + " must be in [0, 1], got " + format_number(v) +
                          " (the other noise weights are rescaled to keep the sum 1)");
  double others = 0.0;
  for (std::size_t j = 0; j < noise.size(); ++j)
    if (j != changed) others += number_of(weight(j));
  if (others == 0.0) {
    if (v == 1.0) return {};
    throw InvalidArgument(label + ": " +
                          (noise.size() == 1 ? name + " is the only noise weight, so it must be 1"
                                             : "the other noise weights are all 0, so " + name +
                                                   " must stay 1 for the weights to sum to 1"));
  }
  const double factor = (1.0 - v) / others;
  if (factor == 1.0) return {};
  std::string note =
      label + ": the other noise weights are scaled by " + readable(factor) + " to keep the sum 1 (";
  bool first = true;
  for (std::size_t j = 0; j < noise.size(); ++j) {
    if (j == changed) continue;
    toml::node& w = weight(j);
    store(w, number_of(w) * factor, label, "noise[" + std::to_string(j + 1) + "].w");
    note += (first ? "" : ", ") + std::string("noise[") + std::to_string(j + 1) +
            "].w = " + readable(number_of(w));
    first = false;
  }
  return note + ")";
}

// A shorter world keeps its targets inside it: a target's last scan is cut to the new K, and a
// target born after it is dropped. Returns the note ("" when no target changes).
std::string fit_targets_to_scans(toml::table& document, const std::string& label) {
  const auto K = document["scans"].value<std::int64_t>();
  toml::array* targets = document["target"].as_array();
  if (!K || targets == nullptr) return "";
  std::size_t cut = 0, dropped = 0;
  for (std::size_t i = targets->size(); i-- > 0;) {
    toml::table* t = (*targets)[i].as_table();
    if (t == nullptr) continue;
    const auto born = (*t)["born"].value<std::int64_t>();
    const auto dies = (*t)["dies"].value<std::int64_t>();
    if (born && *born > *K) {
      targets->erase(targets->begin() + static_cast<std::ptrdiff_t>(i));
      ++dropped;
    } else if (dies && *dies > *K) {
      t->insert_or_assign("dies", *K);
      ++cut;
    }
  }
  if (cut == 0 && dropped == 0) return "";
  std::string note = label + ": ";
  if (cut > 0) note += std::to_string(cut) + " target(s) now end at scan " + std::to_string(*K);
  if (dropped > 0)
    note += std::string(cut > 0 ? ", " : "") + std::to_string(dropped) + " target(s) born after scan " +
            std::to_string(*K) + " dropped";
  return note;
}

toml::table document_of(const Scenario& scenario) {
  try {
    const std::string text = scenario_to_toml(scenario);
    return toml::parse(text, std::string_view("scenario"));
  } catch (const toml::parse_error& e) {
    throw InvalidArgument("the scenario cannot be written as a scenario file: " +
                          std::string(e.description()));
  }
}

}  // namespace

std::string assignment_text(const ScenarioAssignment& assignment) {
  return assignment.key + "=" + format_number(assignment.value);
}

std::string resolve_scenario_key(const Scenario& scenario, const std::string& key) {
  const Key parsed = parse_key(key);
  toml::table document = document_of(scenario);
  const Target target = find(document, parsed, key);
  check_target(parsed, target, key);
  return target.path + (parsed.scale ? "*" : "");
}

EditedScenario edit_scenario(const Scenario& base, const std::vector<ScenarioAssignment>& assignments) {
  toml::table document = document_of(base);
  EditedScenario edited;
  std::string labels;
  for (const ScenarioAssignment& assignment : assignments) {
    const std::string label = assignment_text(assignment);
    labels += (labels.empty() ? "" : ", ") + label;
    if (!std::isfinite(assignment.value))
      throw InvalidArgument(label + ": the value must be a finite number");
    const Key key = parse_key(assignment.key);
    const Target target = find(document, key, assignment.key);
    check_target(key, target, assignment.key);
    if (key.scale)
      scale(*target.node, assignment.value, label, target.path);
    else
      store(*target.node, assignment.value, label, target.path);
    if (target.noise_weight) {
      std::string note = rescale_noise_weights(document, *target.noise_weight, label);
      if (!note.empty()) edited.notes.push_back(std::move(note));
    }
    if (target.path == "scans") {
      std::string note = fit_targets_to_scans(document, label);
      if (!note.empty()) edited.notes.push_back(std::move(note));
    }
  }
  std::ostringstream text;
  text << document;
  try {
    edited.scenario = parse_scenario_toml(text.str(), "edited scenario");
  } catch (const ParseError& e) {
    throw InvalidArgument(labels + ": " + e.message());
  }
  edited.scenario.model.execution = base.model.execution;
  return edited;
}

}  // namespace imfphd
