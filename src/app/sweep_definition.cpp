// The sweep's definition: --set lists and seeds parsed and checked, the members with their directories, every
// member's scenario validated in-process, and the sweep directory's rules (fresh, resumed or refused).
#include <algorithm>
#include <cctype>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "app/sweep_internal.hpp"
#include "core/error.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"

namespace sedem::app {
namespace {

constexpr std::size_t kMaxNameLength = 200;  // of a point directory; file systems allow 255 bytes

std::string trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t");
  if (first == std::string_view::npos) return {};
  return std::string(s.substr(first, s.find_last_not_of(" \t") - first + 1));
}

}  // namespace

namespace sweep_detail {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<Parameter> parse_parameters(const std::vector<std::string>& sets) {
  std::vector<Parameter> params;
  std::vector<std::string> errors;
  for (const auto& text : sets) {
    const std::size_t eq = text.find('=');
    if (eq == std::string::npos || trim(text.substr(0, eq)).empty()) {
      errors.push_back(fmt::format("--set {}: expected key=value1,value2,... (e.g. material.adhesion=0,100)", text));
      continue;
    }
    Parameter p{trim(text.substr(0, eq)), split_set_values(text.substr(eq + 1))};
    if (p.key == "run.seed") {
      errors.push_back(
          fmt::format("--set {}: the seed is swept by --seeds N or --seed-list a,b,c, not by --set", text));
      continue;
    }
    if (std::any_of(params.begin(), params.end(), [&](const Parameter& q) { return q.key == p.key; })) {
      errors.push_back(
          fmt::format("--set {}: key {} is already swept by an earlier --set: expected each key once", text, p.key));
      continue;
    }
    bool is_ok = true;
    std::set<std::string> seen;
    for (const auto& v : p.values) {
      if (v.empty()) {
        errors.push_back(
            fmt::format("--set {}: the list has an empty value: expected key=value1,value2,... with no "
                        "empty entries",
                        text));
        is_ok = false;
        break;
      }
      if (!seen.insert(v).second) {
        errors.push_back(fmt::format("--set {}: value {} appears twice: expected distinct values", text, v));
        is_ok = false;
        break;
      }
    }
    if (is_ok) params.push_back(std::move(p));
  }
  if (!errors.empty()) throw InputError(std::move(errors));
  return params;
}

std::vector<std::int64_t> sweep_seeds(const SweepOptions& o) {
  if (o.seeds > 0 && !o.seed_list.empty())
    throw InputError(fmt::format("--seeds {} and --seed-list: expected only one of them", o.seeds));
  std::vector<std::int64_t> seeds = o.seed_list;
  if (seeds.empty()) {
    if (o.seeds <= 0) throw InputError("sweep: no seeds given: expected --seeds N (seeds 1..N) or --seed-list a,b,c");
    for (int s = 1; s <= o.seeds; ++s) seeds.push_back(s);
  }
  std::set<std::int64_t> seen;
  for (std::int64_t s : seeds) {
    if (s < 0) throw InputError(fmt::format("--seed-list: seed {} is negative: expected integers >= 0", s));
    if (!seen.insert(s).second)
      throw InputError(fmt::format("--seed-list: seed {} appears twice: expected distinct seeds", s));
  }
  return seeds;
}

namespace {

// Keeps letters, digits and ._=+- ; anything else (/, spaces, quotes, brackets, commas) becomes '_'.
std::string safe_name(std::string_view text) {
  std::string out;
  for (char c : text)
    out += std::isalnum(static_cast<unsigned char>(c)) || std::strchr("._=+-", c) != nullptr ? c : '_';
  return out;
}

}  // namespace

// Every member, point by point (the first --set key varies slowest), seeds within a point. A point's directory is
// its "key=value" pairs joined by "__" and made filesystem-safe (none without --set); when two points would get the
// same name or one is too long, every point gets a "pNNN_" prefix (and long names are cut), so names stay unique.
std::vector<Member> enumerate_members(const std::vector<Parameter>& params, const std::vector<std::int64_t>& seeds) {
  std::vector<std::vector<std::string>> points(1);
  for (const auto& p : params) {
    std::vector<std::vector<std::string>> next;
    for (const auto& point : points)
      for (const auto& v : p.values) {
        next.push_back(point);
        next.back().push_back(v);
      }
    points = std::move(next);
  }
  std::vector<std::string> names, labels;
  for (const auto& point : points) {
    std::vector<std::string> pairs, shown;
    for (std::size_t k = 0; k < params.size(); ++k) {
      pairs.push_back(safe_name(params[k].key + "=" + point[k]));
      shown.push_back(params[k].key + "=" + point[k]);
    }
    names.push_back(fmt::format("{}", fmt::join(pairs, "__")));
    labels.push_back(fmt::format("{}", fmt::join(shown, ", ")));
  }
  const std::set<std::string> distinct(names.begin(), names.end());
  const auto too_long = [](const std::string& n) { return n.size() > kMaxNameLength; };
  const bool prefixed = distinct.size() != names.size() || std::any_of(names.begin(), names.end(), too_long);
  if (prefixed) {
    const int width = static_cast<int>(std::to_string(points.size() - 1).size());
    for (std::size_t i = 0; i < names.size(); ++i)
      names[i] = fmt::format("p{:0{}d}_{}", i, width, names[i]).substr(0, kMaxNameLength);
  }
  std::vector<Member> members;
  for (std::size_t i = 0; i < points.size(); ++i)
    for (std::int64_t seed : seeds) {
      Member m{i, seed, points[i], fs::path(names[i]) / fmt::format("seed_{}", seed), {}};
      if (names[i].empty()) m.dir = fmt::format("seed_{}", seed);
      m.label = labels[i].empty() ? fmt::format("seed {}", seed) : fmt::format("{}, seed {}", labels[i], seed);
      members.push_back(std::move(m));
    }
  return members;
}

std::vector<std::string> member_sets(const std::vector<Parameter>& params, const Member& m) {
  std::vector<std::string> sets;
  for (std::size_t k = 0; k < params.size(); ++k) sets.push_back(params[k].key + "=" + m.values[k]);
  sets.push_back(fmt::format("run.seed={}", m.seed));
  return sets;
}

// Loads every member's scenario exactly as its `sedem run` will (file + its --set list) and places the particles of
// each point once, so that bad input stops the sweep before anything starts. Identical messages (the same bad value
// in every member) are reported once; warnings are printed once.
void validate_members(const fs::path& file, const std::vector<Parameter>& params, const std::vector<Member>& members) {
  std::vector<std::string> errors, warnings;
  std::set<std::string> seen_errors, seen_warnings;
  std::set<std::size_t> placed;
  for (const Member& m : members) {
    try {
      LoadResult r = load_scenario(file.string(), member_sets(params, m));
      for (auto& w : r.warnings)
        if (seen_warnings.insert(w).second) warnings.push_back(std::move(w));
      if (placed.insert(m.point).second) {
        try {
          build_particles(r.scenario);
        } catch (const InputError& e) {
          for (const auto& msg : e.messages()) errors.push_back(fmt::format("member {}: {}", m.label, msg));
        }
      }
    } catch (const InputError& e) {
      for (const auto& msg : e.messages())
        if (seen_errors.insert(msg).second) errors.push_back(msg);
    }
  }
  for (const auto& w : warnings) fmt::print(stderr, "sedem: warning: {}\n", w);
  if (!errors.empty()) throw InputError(std::move(errors));
}

Json make_definition(const fs::path& scenario, const std::string& text, const std::vector<Parameter>& params,
                     const std::vector<std::int64_t>& seeds) {
  Json d;
  d["scenario"] = scenario.string();
  d["scenario_text"] = text;
  Json ps = Json::array();
  for (const auto& p : params) ps.push_back(Json{{"key", p.key}, {"values", p.values}});
  d["parameters"] = ps;
  d["seeds"] = seeds;
  return d;
}

namespace {

// What differs between two definitions, for the refusal message.
std::string definition_difference(const Json& old_def, const Json& new_def) {
  std::vector<std::string> what;
  auto differs = [&](const char* key) { return !old_def.contains(key) || old_def[key] != new_def[key]; };
  if (differs("scenario"))
    what.push_back("another scenario file");
  else if (differs("scenario_text"))
    what.push_back("the scenario file has changed since");
  if (differs("parameters")) what.push_back("other --set lists");
  if (differs("seeds")) what.push_back("other seeds");
  return what.empty() ? "another definition" : fmt::format("{}", fmt::join(what, ", "));
}

}  // namespace

// The output directory rules: a new or empty directory starts the sweep; one holding this sweep resumes it; one
// holding another sweep is refused unless --force (then replaced); any other non-empty directory is refused unless
// --force (then used as it is: nothing in it is removed, and members start with `run --force`).
DirPlan check_sweep_dir(const fs::path& dir, const Json& definition, bool force) {
  if (!fs::exists(dir)) return {};
  if (!fs::is_directory(dir)) throw InputError(fmt::format("--output {}: exists and is not a directory", dir.string()));
  if (fs::is_empty(dir)) return {};
  const fs::path file = dir / kDefinitionFile;
  if (!fs::exists(file)) {
    if (force) return {};
    throw InputError(
        fmt::format("--output {}: directory is not empty and holds no sweep (no {}); choose another "
                    "directory, or pass --force to run the sweep in it",
                    dir.string(), kDefinitionFile));
  }
  Json old;
  try {
    old = Json::parse(read_text(file));
  } catch (const Json::exception&) {
    if (force) return {.resume = false, .remove_old = true};
    throw InputError(fmt::format("--output {}: {} cannot be read; pass --force to replace the sweep there",
                                 dir.string(), file.string()));
  }
  const Json old_def = old.contains("definition") ? old["definition"] : Json::object();
  if (old_def == definition) return {.resume = true, .remove_old = false};
  if (force) return {.resume = false, .remove_old = true};
  throw InputError(
      fmt::format("--output {}: holds a sweep of another definition ({}); pass --force to replace it "
                  "(its members are deleted), or choose another directory",
                  dir.string(), definition_difference(old_def, definition)));
}

}  // namespace sweep_detail

std::vector<std::string> split_set_values(std::string_view list) {
  std::vector<std::string> values;
  int depth = 0;
  char quote = 0;
  std::size_t start = 0;
  for (std::size_t i = 0; i < list.size(); ++i) {
    const char c = list[i];
    if (quote) {
      if (c == '\\' && quote == '"')
        ++i;  // an escaped character inside a basic string
      else if (c == quote)
        quote = 0;
    } else if (c == '"' || c == '\'') {
      quote = c;
    } else if (c == '[' || c == '{') {
      ++depth;
    } else if ((c == ']' || c == '}') && depth > 0) {
      --depth;
    } else if (c == ',' && depth == 0) {
      values.push_back(trim(list.substr(start, i - start)));
      start = i + 1;
    }
  }
  values.push_back(trim(list.substr(start)));
  return values;
}

}  // namespace sedem::app
