// `sedem soften`: the scenario's own text with each rescaled value replaced where it stands (comments and layout
// kept), missing keys added under their table, a header saying what changed; checked against softened_scenario
// before it is written atomically; and the dimensionless groups at both moduli.
#include "app/soften.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <sstream>
#include <string_view>

#include <fmt/format.h>
#include <toml++/toml.h>

#include "app/check.hpp"
#include "core/error.hpp"
#include "io/atomic_file.hpp"
#include "scenario/insertion.hpp"
#include "scenario/loader.hpp"
#include "scenario/schema_engine.hpp"

namespace sedem::app {

namespace {

namespace fs = std::filesystem;
using loader_detail::toml_text;

constexpr double kAdhesionExponent = 0.4;  // K_ad ~ E^(2/5) keeps capture (PHYSICS §9)

// E_soft from the command line: a finite number > 0.
double parse_modulus(const std::string& text) {
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || !(v > 0))
    throw InputError(fmt::format("--modulus {}: expected Young's modulus E_soft in (0, inf) (Pa), e.g. 5e8", text));
  return v;
}

// The byte offset of a toml++ position (1-based line and column; a column counts UTF-8 code points).
std::size_t offset_of(std::string_view text, const toml::source_position& at) {
  std::size_t o = 0;
  for (std::uint32_t line = 1; line < at.line && o < text.size(); ++o)
    if (text[o] == '\n') ++line;
  for (std::uint32_t col = 1; col < at.column && o < text.size(); ++col) {
    ++o;
    while (o < text.size() && (static_cast<unsigned char>(text[o]) & 0xC0) == 0x80) ++o;  // continuation bytes
  }
  return o;
}

// The end of the scalar value starting at `begin`: a quoted string, or a bare number up to a separator.
std::size_t token_end(std::string_view text, std::size_t begin) {
  if (begin < text.size() && (text[begin] == '"' || text[begin] == '\'')) {
    const char quote = text[begin];
    std::size_t o = begin + 1;
    while (o < text.size() && text[o] != quote) o += quote == '"' && text[o] == '\\' ? 2 : 1;
    return std::min(o + 1, text.size());
  }
  const std::size_t e = text.find_first_of(" \t\r\n,}]#", begin);
  return e == std::string_view::npos ? text.size() : e;
}

struct Edit {
  std::size_t begin, end;  // replaced bytes [begin, end); begin == end inserts
  std::string text;
};

// The edits to one scenario text, and the lines that say what changed.
class TextEdits {
 public:
  // The text ends with a newline here, so that a key added under a last-line header starts its own line.
  TextEdits(const std::string& text, const std::string& source)
      : original_(text),
        text_(text.empty() || text.back() == '\n' ? text : text + '\n'),
        root_(toml::parse(text_, source)) {}

  const toml::node* node(const std::string& path) const { return root_.at_path(path).node(); }

  // Replaces the value at `path` (if given) by `value`; when absent and `default_value` is set, adds the key.
  void set(const std::string& table, const std::string& key, const std::string& path, double value,
           std::optional<double> default_value, std::string_view unit, std::string_view why) {
    const toml::node* n = node(path);
    const std::optional<double> old = n ? n->value<double>() : default_value;
    if (!old || *old == value) return;
    if (n) {
      const std::size_t b = offset_of(text_, n->source().begin);
      edits_.push_back({b, token_end(text_, b), toml_text(value)});
    } else {
      added_[table] += fmt::format("{} = {}\n", key, toml_text(value));
    }
    changes_.push_back(fmt::format("{}: {} -> {} {} ({}){}", loader_detail::subject(table, key),
                                   n ? loader_detail::show(*n) : toml_text(*old), toml_text(value), unit, why,
                                   n ? "" : ", added"));
  }
  void set_text(const std::string& path, const std::string& value, std::string_view why) {
    const toml::node* n = node(path);
    const std::size_t b = offset_of(text_, n->source().begin);
    edits_.push_back({b, token_end(text_, b), value});
    changes_.push_back(fmt::format("{} -> {} ({})", path, value, why));
  }
  const std::vector<std::string>& changes() const { return changes_; }
  bool empty() const { return edits_.empty() && added_.empty(); }

  // The edited text with `header` in front (the text itself when nothing changed); throws InputError where a key
  // cannot be added under its table.
  std::string apply(const std::string& header, const std::string& source) {
    if (empty()) return original_;
    std::vector<std::string> errors;
    for (const auto& [table, lines] : added_) {
      const std::optional<std::size_t> at = after_header(table);
      if (at) {
        edits_.push_back({*at, *at, lines});
      } else if (const toml::node* t = root_.get(table)) {
        const auto& r = t->source().begin;
        errors.push_back(
            fmt::format("{}:{}:{}: [{}]: sedem soften adds keys under a [{}] header line, and this table "
                        "has none (inline or dotted keys); expected a [{}] table to add:\n{}",
                        source, r.line, r.column, table, table, table, lines));
      } else {
        edits_.push_back({text_.size(), text_.size(), fmt::format("\n[{}]\n{}", table, lines)});
      }
    }
    if (!errors.empty()) throw InputError(errors);
    std::stable_sort(edits_.begin(), edits_.end(), [](const Edit& a, const Edit& b) { return a.begin > b.begin; });
    std::string out = text_;
    for (const Edit& e : edits_) out.replace(std::min(e.begin, out.size()), e.end - e.begin, e.text);
    return header + out;
  }

 private:
  // The offset just after the line `[table]` (a standard table header), if there is one.
  std::optional<std::size_t> after_header(const std::string& table) const {
    std::size_t o = 0;
    while (o < text_.size()) {
      const std::size_t end = std::min(text_.find('\n', o), text_.size());
      std::string_view line(text_.data() + o, end - o);
      line.remove_prefix(std::min(line.find_first_not_of(" \t"), line.size()));
      if (line.starts_with('[') && !line.starts_with("[[")) {
        const std::size_t close = line.find(']');
        std::string name(line.substr(1, close == std::string_view::npos ? 0 : close - 1));
        name.erase(std::remove_if(name.begin(), name.end(), [](char c) { return c == ' ' || c == '\t'; }), name.end());
        if (name == table) return std::min(end + 1, text_.size());
      }
      o = end + 1;
    }
    return std::nullopt;
  }

  std::string original_, text_;
  toml::table root_;
  std::vector<Edit> edits_;
  std::map<std::string, std::string> added_;  // table -> "key = value\n" lines to add
  std::vector<std::string> changes_;
};

std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The default output: FILE's stem + "-E<E_soft>.toml" beside FILE.
fs::path default_output(const std::string& file, double e_soft) {
  const fs::path p(file);
  return p.parent_path() / fmt::format("{}-E{}.toml", p.stem().string(), toml_text(e_soft));
}

// The numbers of two scenarios that the text edits set agree to round-off (a permeability divided is not a
// resistance multiplied); then the rest of their resolved texts must be identical.
void expect_same(Scenario expected, Scenario got, const std::string& file) {
  std::vector<double*> a{&expected.material.youngs_modulus,
                         &expected.material.adhesion,
                         &expected.bottom_adhesion,
                         &expected.piston_pressure,
                         &expected.outlet_pressure,
                         &expected.filter_resistance,
                         &expected.piston_mass,
                         &expected.dt_value};
  std::vector<double*> b{
      &got.material.youngs_modulus, &got.material.adhesion, &got.bottom_adhesion, &got.piston_pressure,
      &got.outlet_pressure,         &got.filter_resistance, &got.piston_mass,     &got.dt_value};
  for (std::size_t k = 0; k < expected.species.size() && k < got.species.size(); ++k) {
    a.insert(a.end(), {&expected.species[k].material.youngs_modulus, &expected.species[k].material.adhesion});
    b.insert(b.end(), {&got.species[k].material.youngs_modulus, &got.species[k].material.adhesion});
  }
  for (std::size_t k = 0; k < a.size(); ++k)
    if (std::abs(*a[k] - *b[k]) <= 1e-12 * std::abs(*a[k])) *b[k] = *a[k];
  expected.output = got.output;  // [run] output defaults to the file's stem
  expected.source_file = got.source_file;
  if (to_resolved_toml(expected) != to_resolved_toml(got))
    throw RuntimeError(
        fmt::format("sedem soften: internal error: the rewritten text of {} does not load to the "
                    "softened scenario; please report it",
                    file));
}

}  // namespace

Scenario softened_scenario(const Scenario& s, double e_ref, double e_soft) {
  const double f = e_soft / e_ref, fa = std::pow(f, kAdhesionExponent);
  Scenario out = s;
  auto material = [&](Material& m) {
    m.youngs_modulus = m.youngs_modulus == e_ref ? e_soft : m.youngs_modulus * f;
    m.adhesion *= fa;
  };
  material(out.material);
  for (Species& sp : out.species) material(sp.material);
  out.bottom_adhesion *= fa;
  if (s.piston_mode != "none") {
    out.piston_pressure *= f;
    out.outlet_pressure *= f;
    out.filter_resistance *= f;
    out.piston_mass *= f;
  }
  if (s.dt_mode == "fixed") out.dt_value /= std::pow(f, kAdhesionExponent);
  return out;
}

int soften_scenario(const SoftenOptions& o) {
  const double e_soft = parse_modulus(o.modulus);
  LoadResult loaded = load_scenario(o.file);
  for (const auto& w : loaded.warnings) fmt::print(stderr, "sedem: warning: {}\n", w);
  const Scenario& s = loaded.scenario;
  const fs::path out = o.output.empty() ? default_output(o.file, e_soft) : fs::path(o.output);
  std::error_code ec;
  const fs::path out_dir = fs::absolute(out, ec).parent_path();
  if (out.filename().empty() || fs::is_directory(out, ec))
    throw InputError(fmt::format("--output {}: expected the path of the softened scenario file (NEW.toml)", o.output));
  if (!fs::is_directory(out_dir, ec))
    throw InputError(fmt::format("--output {}: the directory {} does not exist", out.string(), out_dir.string()));
  if (fs::exists(fs::symlink_status(out, ec)) && !o.force)
    throw InputError(fmt::format("{}: exists; sedem soften does not replace a file unless --force", out.string()));

  const Particles particles = build_particles(s);
  const std::vector<physics::GroupEntry> before = scenario_groups(s, particles);
  const double e_ref = before.front().value;  // the "E" row: the material of the largest particle
  const double f = e_soft / e_ref, fa = std::pow(f, kAdhesionExponent);

  const std::string text = read_text(o.file);
  TextEdits edits(text, o.file);
  std::vector<std::string> errors;
  std::vector<std::string> prefixes{"material"};
  for (std::size_t k = 0; k < s.species.size(); ++k) prefixes.push_back(fmt::format("species[{}].material", k));
  for (std::size_t k = 0; k < prefixes.size(); ++k) {
    const std::string& pre = prefixes[k];
    const std::string label = k == 0 ? "material" : fmt::format("species.{}.material", k - 1);
    const Material& m = k == 0 ? s.material : s.species[k - 1].material;
    const std::optional<double> e_default = k == 0 ? std::optional<double>(Material{}.youngs_modulus) : std::nullopt;
    edits.set(label, "youngs_modulus", pre + ".youngs_modulus",
              m.youngs_modulus == e_ref ? e_soft : m.youngs_modulus * f, e_default, "Pa",
              m.youngs_modulus == e_ref ? "E_soft" : "x f");
    if (const toml::node* dlvo = edits.node(pre + ".dlvo"); dlvo && f != 1) {
      const auto& r = dlvo->source().begin;
      errors.push_back(
          fmt::format("{}:{}:{}: [{}.dlvo]: sedem soften rescales K_ad as E^(2/5), but here it is "
                      "computed from DLVO parameters; expected [{}] adhesion = {} (N/m, the value they "
                      "give) in place of the dlvo table",
                      o.file, r.line, r.column, label, label, toml_text(m.adhesion)));
    } else if (edits.node(pre + ".adhesion")) {
      edits.set(label, "adhesion", pre + ".adhesion", m.adhesion * fa, std::nullopt, "N/m", "x f^(2/5): keeps capture");
    }
  }
  if (edits.node("walls.bottom_adhesion"))
    edits.set("walls", "bottom_adhesion", "walls.bottom_adhesion", s.bottom_adhesion * fa, std::nullopt, "N/m",
              "x f^(2/5): keeps capture at the floor");
  if (s.piston_mode != "none") {
    const std::string_view why = "x f: keeps the piston contacts' overlap";
    edits.set("piston", "pressure", "piston.pressure", s.piston_pressure * f, Scenario{}.piston_pressure, "Pa", why);
    edits.set("piston", "outlet_pressure", "piston.outlet_pressure", s.outlet_pressure * f, std::nullopt, "Pa", why);
    const std::string_view speed = "keeps the free piston speed (P_press - P0)/(mu0 R_m)";
    if (const toml::node* k_f = edits.node("piston.filter_permeability"))
      edits.set("piston", "filter_permeability", "piston.filter_permeability", k_f->value<double>().value_or(0) / f,
                std::nullopt, "m^2", fmt::format("/ f: {}", speed));
    else
      edits.set("piston", "filter_resistance", "piston.filter_resistance", s.filter_resistance * f,
                Scenario{}.filter_resistance, "1/m", fmt::format("x f: {}", speed));
    if (s.piston_mode == "massive")
      edits.set("piston", "mass", "piston.mass", s.piston_mass * f, std::nullopt, "kg",
                "x f: keeps the piston's response time");
  }
  if (s.dt_mode == "fixed")
    edits.set("time_step", "value", "time_step.value", s.dt_value / fa, std::nullopt, "s",
              "x f^(-2/5): keeps the steps per contact time");
  if (!errors.empty()) throw InputError(errors);
  const fs::path in_dir = fs::absolute(fs::path(o.file), ec).parent_path().lexically_normal();
  if (s.insertion_mode == "file" && in_dir != out_dir.lexically_normal()) {
    const fs::path rel = fs::path(s.insertion_file).lexically_relative(out_dir.lexically_normal());
    edits.set_text("insertion.file", toml_text((rel.empty() ? fs::path(s.insertion_file) : rel).generic_string()),
                   "relative to the new file");
  }

  std::string header;
  if (!edits.empty()) {
    header = fmt::format(
        "# Softened by `sedem soften` from {}:\n#   E = {} -> {} Pa, f = E_soft/E = {:.6g} (PHYSICS §9, §15). Changed:\n",
        o.file, toml_text(e_ref), toml_text(e_soft), f);
    for (const std::string& c : edits.changes()) header += "#   " + c + "\n";
    header +=
        "# Kept: switch_band (the dead band, relative to v_t, which does not depend on E) and chatter_guard (relative "
        "to\n# the kick of one switch at the run's own dt), as a case and its softened twin must (PHYSICS §15). The "
        "Bond\n# number F_ad/w_b and P/sigma_y are not kept: `sedem check` on this file prints the groups.\n";
  }
  const std::string new_text = edits.apply(header, o.file);
  LoadResult soft = load_scenario_string(new_text, out.string());
  expect_same(softened_scenario(s, e_ref, e_soft), soft.scenario, o.file);
  const std::vector<physics::GroupEntry> after = scenario_groups(soft.scenario, particles);

  fmt::print("sedem soften: {} -> {}: E = {} -> {} Pa (f = {:.6g})\n", o.file, out.string(), toml_text(e_ref),
             toml_text(e_soft), f);
  for (const std::string& c : edits.changes()) fmt::print("  {}\n", c);
  if (edits.empty()) fmt::print("  nothing to rescale: the file is written unchanged\n");
  fmt::print("dimensionless groups at the original and the softened E:\n");
  print_groups(before, &after);
  report_sanity(soft.scenario, particles, stderr);
  for (const physics::GroupEntry& g : after)
    if ((g.symbol == "delta_eq/r" || g.symbol == "delta_P/r") && g.value > s.max_overlap)
      fmt::print(stderr,
                 "sedem: warning: {} = {:.3g} at E = {} Pa is above [output] max_overlap = {:g}: the run will "
                 "stop on it\n",
                 g.symbol, g.value, toml_text(e_soft), s.max_overlap);
  io::write_file_atomic(out, new_text);
  fmt::print("wrote {}\n", out.string());
  return 0;
}

}  // namespace sedem::app
