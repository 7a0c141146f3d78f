// Scenario loader: TOML text and --set overrides read through the schema into a Scenario ([material] with its
// [dlvo], the [[species]] array), then the cross-key resolve rules (resolve.cpp); every problem in one InputError.
#include "scenario/loader.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>
#include <utility>

#include "core/error.hpp"
#include "physics/dlvo.hpp"
#include "scenario/resolve.hpp"
#include "scenario/sedem_schema.hpp"
#include "scenario/size_distribution.hpp"
#include "scenario/stages.hpp"

namespace sedem {
namespace {

using namespace loader_detail;
namespace fs = std::filesystem;

constexpr double fraction_tolerance = 1e-9;  // discrete fractions must sum to 1 within this [1]

// [material] or a species' material override; [dlvo] starts from the material's current DLVO parameters.
void read_material(const toml::table& t, const std::string& label, Material& m, Issues& is) {
  read_table(t, label, schema().material, m, is);
  const toml::node* d = t.get("dlvo");
  if (!d) {
    if (t.contains("adhesion")) m.dlvo.reset();
    return;
  }
  if (t.contains("adhesion")) contradiction(is, t, label, "dlvo", "adhesion");
  const toml::table* dt = sub_table(*d, label, "dlvo", is);
  const std::size_t before = is.errors.size();
  DlvoParams p = m.dlvo.value_or(DlvoParams{});
  if (dt) read_table(*dt, label + ".dlvo", schema().dlvo, p, is);
  if (!dt || is.errors.size() != before) return;
  m.dlvo = p;
  m.adhesion = physics::dlvo_adhesion(p);
  if (m.adhesion < 0)
    is.error(dt, fmt::format("[{}.dlvo]: gives adhesion K_ad = {:.3g} N/m (double-layer repulsion dominates); "
                             "expected a value in [0, inf) (N/m)",
                             label, m.adhesion));
}

void check_discrete(const toml::table& t, const std::string& label, const SizeDistribution& d, Issues& is) {
  const toml::node* at = t.get("fractions");
  if (d.kind != "discrete" || !at || !(t.contains("radii") || t.contains("diameters"))) return;
  const double sum = std::accumulate(d.fractions.begin(), d.fractions.end(), 0.0);
  if (d.radii.empty() || d.radii.size() != d.fractions.size())
    is.error(at, fmt::format("{} = {}: expected one fraction per radius ({} radii)", subject(label, "fractions"),
                             show(*at), d.radii.size()));
  else if (std::abs(sum - 1) > fraction_tolerance)
    is.error(at, fmt::format("{} = {}: fractions sum to {}; expected a sum of 1 (within {})",
                             subject(label, "fractions"), show(*at), sum, fraction_tolerance));
}

// kind = "table": at least two sizes, strictly increasing, one cumulative value each, rising from 0 to 1.
void check_table(const toml::table& t, const std::string& label, const SizeDistribution& d, Issues& is) {
  const std::string_view size_key = t.contains("diameters") ? "diameters" : "radii";
  const toml::node* sizes = t.get(size_key);
  const toml::node* at = t.get("cumulative");
  if (d.kind != "table" || !sizes || !at || !sizes->is_array() || !at->is_array()) return;
  const auto element = [](const toml::node* n, std::size_t k) { return n->as_array()->get(k); };
  if (d.radii.size() < 2)
    return is.error(sizes, fmt::format("{} = {}: expected at least 2 sizes (the ends of the distribution)",
                                       subject(label, size_key), show(*sizes)));
  for (std::size_t k = 1; k < d.radii.size(); ++k)
    if (!(d.radii[k] > d.radii[k - 1]))
      return is.error(element(sizes, k),
                      fmt::format("{}[{}] = {}: not above entry {} ({}); expected strictly increasing sizes (m)",
                                  subject(label, size_key), k, show(*element(sizes, k)), k - 1,
                                  show(*element(sizes, k - 1))));
  if (d.cumulative.size() != d.radii.size())
    return is.error(at, fmt::format("{} = {}: {} values; expected one cumulative value per size ({} {})",
                                    subject(label, "cumulative"), show(*at), d.cumulative.size(), d.radii.size(),
                                    size_key));
  if (d.cumulative.front() != 0)
    return is.error(element(at, 0), fmt::format("{}[0] = {}: expected 0 at the smallest size (the distribution "
                                                "starts there)",
                                                subject(label, "cumulative"), show(*element(at, 0))));
  for (std::size_t k = 1; k < d.cumulative.size(); ++k)
    if (d.cumulative[k] < d.cumulative[k - 1])
      return is.error(element(at, k), fmt::format("{}[{}] = {}: below entry {} ({}); expected non-decreasing values "
                                                  "(a cumulative distribution)",
                                                  subject(label, "cumulative"), k, show(*element(at, k)), k - 1,
                                                  show(*element(at, k - 1))));
  if (std::abs(d.cumulative.back() - 1) > fraction_tolerance)
    is.error(element(at, d.cumulative.size() - 1),
             fmt::format("{}[{}] = {}: expected 1 (within {}) at the largest size (the distribution ends there)",
                         subject(label, "cumulative"), d.cumulative.size() - 1,
                         show(*element(at, d.cumulative.size() - 1)), fraction_tolerance));
}

// Each size is given as a radius or a diameter key, exactly one of them, when its kind needs it.
void check_size_keys(const toml::table& t, const std::string& label, const SizeDistribution& d, Issues& is) {
  struct Pair {
    std::string_view radius, diameter;
    bool needed;
    std::string_view when;
  };
  const bool sized = d.kind == "discrete" || d.kind == "table";
  const std::array<Pair, 3> pairs{{{"radius", "diameter", d.kind == "mono", "kind = \"mono\""},
                                   {"radii", "diameters", sized, "kind = \"discrete\" or \"table\""},
                                   {"median", "median_diameter", d.kind == "lognormal", "kind = \"lognormal\""}}};
  for (const Pair& p : pairs) {
    if (!p.needed) continue;
    if (t.contains(p.radius) && t.contains(p.diameter)) {
      contradiction(is, t, label, p.radius, p.diameter);
    } else if (!t.contains(p.radius) && !t.contains(p.diameter)) {
      const bool array = p.radius == "radii";
      is.error(&t, fmt::format("{}: missing; required when {}: expected {} in (0, inf) (m), or {}",
                               subject(label, p.radius), p.when, array ? "an array of floats, each" : "a float",
                               p.diameter));
    }
  }
}

void read_species(const toml::node* n, Scenario& s, Issues& is) {
  if (!n) return;
  const toml::array* list = n->as_array();
  if (!list || !list->is_array_of_tables()) {
    is.error(n, "[species]: expected [[species]] tables");
    return;
  }
  const Schema& sc = schema();
  for (std::size_t i = 0; i < list->size(); ++i) {
    const toml::table& t = *list->get(i)->as_table();
    const std::string label = fmt::format("species.{}", i);
    Species sp;
    sp.name = fmt::format("species{}", i);
    sp.material = s.material;
    read_table(t, label, sc.species, sp, is);
    if (t.contains("radius") && t.contains("diameter")) contradiction(is, t, label, "radius", "diameter");
    if (const toml::node* d = t.get("distribution")) {
      for (std::string_view key : {"radius", "diameter"})
        if (t.contains(key)) contradiction(is, t, label, key, "distribution");
      if (const auto* dt = sub_table(*d, label, "distribution", is)) {
        const std::string sub = label + ".distribution";
        read_table(*dt, sub, sc.distribution, sp.distribution, is);
        check_size_keys(*dt, sub, sp.distribution, is);
        check_discrete(*dt, sub, sp.distribution, is);
        check_table(*dt, sub, sp.distribution, is);
        if (sp.distribution.kind != "mono") sp.distribution.basis = basis_of(sp.distribution);  // resolved
      }
    }
    if (const toml::node* m = t.get("material"))
      if (const auto* mt = sub_table(*m, label, "material", is))
        read_material(*mt, label + ".material", sp.material, is);
    if (t.contains("volume_fraction") && t.contains("count")) contradiction(is, t, label, "volume_fraction", "count");
    s.species.push_back(std::move(sp));
  }
}

Scenario read_scenario(const toml::table& root, Issues& is) {
  const Schema& sc = schema();
  Scenario s;
  s.source_file = is.source;
  std::vector<std::string_view> names;
  for (const auto& table : sc.tables) names.push_back(table.first);
  names.push_back("stage");  // read by read_stages, after the base scenario
  for (auto&& [key, node] : root)
    if (std::find(names.begin(), names.end(), key.str()) == names.end())
      is.error(key.source(), fmt::format("[{}]: unknown table; {}", key.str(), suggest(key.str(), names)));
  for (const auto& [name, table] : sc.tables) {
    const toml::node* n = root.get(name);
    if (!n || name == "material" || name == "species") continue;
    if (const auto* t = sub_table(*n, "", name, is)) read_table(*t, name, table, s, is);
  }
  if (const toml::node* n = root.get("material"))
    if (const auto* t = sub_table(*n, "", "material", is)) read_material(*t, "material", s.material, is);
  read_species(root.get("species"), s, is);
  check_and_resolve(root, s, is);
  return s;
}

// `--set dotted.key=value`: the value is TOML (number, bool, string, array); a bare word is a string.
void apply_override(toml::table& root, const std::string& text, Issues& is) {
  const std::string label = "--set " + text;
  const std::size_t eq = text.find('=');
  if (eq == std::string::npos || eq == 0) return is.error_text(label + ": expected dotted.key=value");
  if (const std::string key = text.substr(0, eq); key.find('[') != std::string::npos) {
    // species[0].radius -> species.0.radius: an index is a key of its own after a dot.
    std::string dotted;
    for (std::size_t i = 0; i < key.size(); ++i) {
      if (key[i] == '[')
        dotted += '.';
      else if (key[i] != ']')
        dotted += key[i];
    }
    return is.error_text(fmt::format("{}: an array entry is written with a dot before its index: --set {}{}", label,
                                     dotted, text.substr(eq)));
  }
  toml::table doc;
  try {
    doc = toml::parse("v = " + text.substr(eq + 1), label);
  } catch (const toml::parse_error&) {
  }
  try {
    if (doc.size() != 1 || !doc.contains("v")) doc = toml::parse("v = " + toml_text(text.substr(eq + 1)), label);
  } catch (const toml::parse_error& e) {
    return is.error_text(fmt::format("{}: {}", label, e.description()));
  }
  toml::node& value = *doc.get("v");
  const toml::source_region at = value.source();
  const auto new_table = [&] {  // an empty table located at the --set argument
    toml::table created = toml::parse("t = {}", label);
    return std::move(*created.get_as<toml::table>("t"));
  };

  std::vector<std::string> path;
  std::stringstream keys(text.substr(0, eq));
  for (std::string k; std::getline(keys, k, '.');) path.push_back(k);
  toml::node* cur = &root;
  for (std::size_t i = 0; i + 1 < path.size(); ++i) {
    if (auto* a = cur->as_array()) {
      std::size_t index = a->size() + 1;  // not an index unless it parses completely
      const char* const end = path[i].data() + path[i].size();
      if (const auto r = std::from_chars(path[i].data(), end, index); r.ec != std::errc{} || r.ptr != end)
        index = a->size() + 1;
      if (index > a->size())
        return is.error_text(fmt::format("{}: no [{}] entry {} (there are {}; index {} appends one)", label,
                                         path[i - 1], path[i], a->size(), a->size()));
      if (index == a->size()) a->push_back(new_table());
      cur = a->get(index);
    } else if (auto* t = cur->as_table()) {
      if (!t->contains(path[i])) t->insert(toml::key(path[i], toml::source_region(at)), new_table());
      cur = t->get(path[i]);
    } else {
      return is.error_text(fmt::format("{}: '{}' is a value, not a table", label, path[i - 1]));
    }
  }
  auto* t = cur->as_table();
  if (!t)
    return is.error_text(fmt::format("{}: '{}' is {}, not a table", label, path[path.size() - 2],
                                     cur->is_array() ? "an array (give the whole array as [a, b])" : "a value"));
  value.visit([&](auto&& v) { t->insert_or_assign(toml::key(path.back(), toml::source_region(at)), std::move(v)); });
}

}  // namespace

LoadResult load_scenario_string(std::string_view toml_text_in, const std::string& source_name,
                                const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(toml_text_in, source_name);
  } catch (const toml::parse_error& e) {
    const auto line = e.source().begin.line, column = e.source().begin.column;
    std::string what;
    for (const unsigned char c : e.description())
      what += c < 0x20 || c == 0x7f ? fmt::format("\\x{:02x}", c) : std::string(1, static_cast<char>(c));
    // An array left open makes the parser read the next key as a value ("expected 'true', saw 'tra'").
    if (const auto [l, c] = open_array_before(toml_text_in, line); l > 0 && l < line)
      what = fmt::format("unterminated array: the '[' at {}:{} has no closing ']' (the parser says: {})", l, c, what);
    throw InputError(fmt::format("{}:{}:{}: {}{}", source_name, line, column, what,
                                 excerpt(toml_text_in, line, column)));
  }
  Issues is{.source = source_name};
  for (const auto& o : overrides) apply_override(root, o, is);
  Scenario s = read_scenario(root, is);
  record_locations(root, "", source_name, s.where);
  if (is.errors.empty()) {  // each stage is the base scenario with its changes: read only a valid base
    const ReadScenario read = [&](const toml::table& r, Issues& stage_issues) {
      Scenario staged = read_scenario(r, stage_issues);
      record_locations(r, "", source_name, staged.where);
      return staged;
    };
    read_stages(root.get("stage"), root, s, read, is);
  }
  if (!is.errors.empty()) throw InputError(Issues::sorted(std::move(is.errors)));
  return {std::move(s), Issues::sorted(std::move(is.warnings))};
}

LoadResult load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  if (const std::string why = unreadable_file(path); !why.empty())
    throw InputError(fmt::format("{}: cannot read the scenario file: {}", path, why));
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(fmt::format("{}: cannot read the scenario file", path));
  return load_scenario_string(text.str(), path, overrides);
}

}  // namespace sedem
