// Scenario loader: one schema entry per key drives reading, range checks, the resolved writer and the reference;
// the checks that span keys (exclusive options, packing, box size) and the load-time defaults follow it.
#include "scenario/loader.hpp"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numeric>
#include <sstream>
#include <type_traits>
#include <utility>

#include "core/error.hpp"
#include "core/units.hpp"
#include "io/csv.hpp"
#include "physics/dlvo.hpp"

namespace sedem {
namespace {

namespace fs = std::filesystem;

constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double packing_limit = 0.64;       // random close packing: a larger solids fraction cannot be inserted [1]
constexpr double max_particles = 1e8;        // per species on one machine (24 GiB at ~200 B/particle)
constexpr double insertion_warning = 0.35;   // above this random sequential insertion may stall [1]
constexpr double fraction_tolerance = 1e-9;  // discrete fractions must sum to 1 within this [1]

bool from_set(const toml::source_region& r) { return r.path && r.path->starts_with("--set "); }

// Collected problems, each "location: message"; listed in file order when thrown.
struct Issues {
  struct Entry {
    std::uint32_t line, column;  // sort key; --set and unlocated entries go last
    std::string text;
  };
  std::string source;  // scenario name: the location of nodes without a source (tables created by --set)
  std::vector<Entry> errors = {}, warnings = {};

  void error(const toml::source_region& r, std::string_view what) { errors.push_back(entry(r, what)); }
  void error(const toml::node* n, std::string_view what) { error(n ? n->source() : toml::source_region{}, what); }
  void warn(const toml::node* n, std::string_view what) {
    warnings.push_back(entry(n ? n->source() : toml::source_region{}, what));
  }
  void error_text(std::string text) { errors.push_back({UINT32_MAX, 0, std::move(text)}); }

  Entry entry(const toml::source_region& r, std::string_view what) const {
    if (!r.path) return {UINT32_MAX, 0, fmt::format("{}: {}", source, what)};
    if (from_set(r)) return {UINT32_MAX, 0, fmt::format("{}: {}", *r.path, what)};
    return {r.begin.line, r.begin.column, fmt::format("{}:{}:{}: {}", *r.path, r.begin.line, r.begin.column, what)};
  }
  static std::vector<std::string> sorted(std::vector<Entry> list) {
    std::stable_sort(list.begin(), list.end(), [](const Entry& a, const Entry& b) {
      return std::tie(a.line, a.column) < std::tie(b.line, b.column);
    });
    std::vector<std::string> texts;
    for (auto& e : list) texts.push_back(std::move(e.text));
    return texts;
  }
};

std::string show(const toml::node& n);

std::string subject(const std::string& label, std::string_view key) {
  return label.empty() ? fmt::format("[{}]", key) : fmt::format("[{}] {}", label, key);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string suggest(std::string_view key, const std::vector<std::string_view>& known) {
  const auto best = std::min_element(known.begin(), known.end(),
                                     [&](auto a, auto b) { return edit_distance(key, a) < edit_distance(key, b); });
  if (best != known.end() && edit_distance(key, *best) <= std::max<std::size_t>(2, key.size() / 2))
    return fmt::format("did you mean '{}'?", *best);
  return fmt::format("known keys: {}", fmt::join(known, ", "));
}

// Allowed interval of a number; brackets "[]", "[)", "(]" or "()".
struct Range {
  double lo = -inf, hi = inf;
  std::string_view brackets = "()";
  std::string_view label = {};  // replaces the numeric text, e.g. "[-pi/2, pi/2]"

  bool contains(double v) const {
    return (brackets[0] == '[' ? v >= lo : v > lo) && (brackets[1] == ']' ? v <= hi : v < hi);
  }
  std::string text() const {
    return label.empty() ? fmt::format("{}{}, {}{}", brackets[0], lo, hi, brackets[1]) : std::string(label);
  }
};
constexpr Range positive{0, inf, "()"}, non_negative{0, inf, "[)"}, any_value{};
constexpr Range in(double lo, double hi, std::string_view brackets = "[]") { return {lo, hi, brackets}; }

std::string_view unit_text(std::string_view unit) { return unit == "1" ? "dimensionless" : unit; }

template <class M>
struct is_vector : std::false_type {};
template <class E>
struct is_vector<std::vector<E>> : std::true_type {};

template <class M>
constexpr std::string_view type_name() {
  if constexpr (std::is_same_v<M, bool>)
    return "boolean";
  else if constexpr (std::is_same_v<M, std::string>)
    return "string";
  else if constexpr (std::is_same_v<M, std::vector<double>>)
    return "array of floats";
  else if constexpr (is_vector<M>::value)
    return "array of integers";
  else if constexpr (std::is_floating_point_v<M>)
    return "float";
  else
    return "integer";
}

// Reads one scalar into out; returns the complaint, empty when accepted. Integers are accepted as floats.
template <class M>
std::string read_scalar(const toml::node& n, M& out, const Range& r, std::string_view unit) {
  const std::string allowed = fmt::format("{} ({})", r.text(), unit_text(unit));
  if constexpr (std::is_same_v<M, bool>) {
    if (!n.is_boolean()) return "expected true or false";
    out = n.as_boolean()->get();
  } else if constexpr (std::is_same_v<M, std::string>) {
    if (!n.is_string()) return "expected a string";
    out = n.as_string()->get();
  } else if constexpr (std::is_floating_point_v<M>) {
    if (!n.is_number()) return "expected a number in " + allowed;
    const double v = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
    if (!std::isfinite(v)) return "expected a finite value in " + allowed;
    if (!r.contains(v)) return "expected a value in " + allowed;
    out = v;
  } else {
    if (!n.is_integer()) return "expected an integer in " + allowed;
    const std::int64_t v = n.as_integer()->get();
    if (!r.contains(static_cast<double>(v))) return "expected an integer in " + allowed;
    out = static_cast<M>(v);
  }
  return {};
}

// complain(node, key suffix such as "[2]", what was expected)
using Complain = std::function<void(const toml::node&, std::string_view, std::string_view)>;

template <class M>
void read_value(const toml::node& n, M& out, const Range& r, std::string_view unit, const Complain& complain) {
  if constexpr (is_vector<M>::value) {
    const toml::array* a = n.as_array();
    if (!a)
      return complain(n, "", fmt::format("expected an {}, each in {} ({})", type_name<M>(), r.text(), unit_text(unit)));
    M values(a->size());
    for (std::size_t i = 0; i < a->size(); ++i)
      if (auto why = read_scalar(*a->get(i), values[i], r, unit); !why.empty())
        complain(*a->get(i), fmt::format("[{}]", i), why);
    out = std::move(values);
  } else if (auto why = read_scalar(n, out, r, unit); !why.empty()) {
    complain(n, "", why);
  }
}

template <class M>
std::string toml_text(const M& v) {
  if constexpr (is_vector<M>::value) {
    std::vector<std::string> items;
    for (const auto& e : v) items.push_back(toml_text(e));
    return fmt::format("[{}]", fmt::join(items, ", "));
  } else if constexpr (std::is_same_v<M, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<M, std::string>) {
    std::string t = "\"";
    for (const unsigned char c : v)
      t += c == '"' || c == '\\' ? fmt::format("\\{}", char(c))
           : c < 0x20 || c == 0x7f ? fmt::format("\\u{:04x}", c)
                                 : std::string(1, char(c));
    return t + "\"";
  } else if constexpr (std::is_floating_point_v<M>) {
    char buffer[32];  // shortest fixed and scientific texts that read back to v, exponent as in 5e-5; keep the shorter
    const std::string fixed = fmt::format("{}", v);
    std::string exponent(buffer, std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::scientific).ptr);
    if (const auto e = exponent.find('e'); e != std::string::npos) {
      const std::size_t digits = exponent.find_first_not_of("+-0", e + 1);
      exponent = exponent.substr(0, e + 1) + (exponent[e + 1] == '-' ? "-" : "") +
                 (digits == std::string::npos ? "0" : exponent.substr(digits));
    }
    const std::string& t = exponent.size() < fixed.size() ? exponent : fixed;
    return t.find_first_of(".en") == std::string::npos ? t + ".0" : t;
  } else {
    return fmt::format("{}", v);
  }
}

// A value as the user wrote it (numbers in shortest form).
std::string show(const toml::node& n) {
  return n.visit([](const auto& v) -> std::string {
    using V = std::remove_cvref_t<decltype(v)>;
    if constexpr (std::is_same_v<V, toml::table>) {
      return "{...}";
    } else if constexpr (std::is_same_v<V, toml::array>) {
      std::vector<std::string> items;
      for (const auto& e : v) items.push_back(show(e));
      return fmt::format("[{}]", fmt::join(items, ", "));
    } else if constexpr (std::is_same_v<V, toml::value<toml::date>> || std::is_same_v<V, toml::value<toml::time>> ||
                         std::is_same_v<V, toml::value<toml::date_time>>) {
      std::ostringstream os;
      os << v;
      return os.str();
    } else {
      return toml_text(v.get());
    }
  });
}

// One key of one table of T.
template <class T>
struct Field {
  std::string_view key, type, unit;
  std::string range;  // allowed values as printed in messages and the reference
  std::string_view meaning;
  std::function<void(const toml::node&, T&, const Complain&)> read = {};
  std::function<std::string(const T&)> write = {};  // TOML text of the value; empty for input-only shorthands
  std::function<void(T&)> reset = {};               // back to the default
  std::string_view default_text = {};               // reference text replacing the written default (auto, none)
  std::function<bool(const T&)> relevant = {};  // false: not written; given anyway with a relevant_text: warned, reset
  std::string_view relevant_text = {};          // the condition in words, e.g. `kind = "mono"`
  bool required = false;                        // must be given while relevant

  Field when(std::function<bool(const T&)> pred, std::string_view text, bool is_required = false) && {
    relevant = std::move(pred), relevant_text = text, required = is_required;
    return std::move(*this);
  }
  Field written_if(std::function<bool(const T&)> pred) && {
    relevant = std::move(pred);
    return std::move(*this);
  }
  Field default_note(std::string_view text) && {
    default_text = text;
    return std::move(*this);
  }
};

template <class T, class M>
Field<T> field(std::string_view key, M T::*member, std::string_view unit, Range r, std::string_view meaning) {
  return {.key = key,
          .type = type_name<M>(),
          .unit = unit,
          .range = is_vector<M>::value ? "each in " + r.text() : r.text(),
          .meaning = meaning,
          .read = [=](const toml::node& n, T& t, const Complain& c) { read_value(n, t.*member, r, unit, c); },
          .write = [=](const T& t) { return toml_text(t.*member); },
          .reset = [=](T& t) { t.*member = T{}.*member; }};
}

template <class T, class M>  // boolean or string
Field<T> field(std::string_view key, M T::*member, std::string_view meaning) {
  Field<T> f = field(key, member, "", any_value, meaning);
  f.range = std::is_same_v<M, bool> ? "true, false" : "any";
  return f;
}

template <class T>
Field<T> choice(std::string_view key, std::string T::*member, const std::vector<std::string_view>& options,
                std::string_view meaning) {
  std::vector<std::string> quoted;
  for (auto o : options) quoted.push_back(fmt::format("\"{}\"", o));
  Field<T> f = field(key, member, meaning);
  f.range = fmt::format("one of {}", fmt::join(quoted, ", "));
  f.read = [options, expected = "expected " + f.range, member](const toml::node& n, T& t, const Complain& c) {
    const auto* s = n.as_string();
    if (!s || std::find(options.begin(), options.end(), s->get()) == options.end()) return c(n, "", expected);
    t.*member = s->get();
  };
  return f;
}

template <class T>
struct TableSchema {
  std::vector<Field<T>> fields;
  std::vector<std::pair<std::string_view, std::string_view>> subtables = {};  // key, meaning; read by the owner
};

struct Schema {
  std::vector<std::pair<std::string, TableSchema<Scenario>>> tables;  // file order; material, species have their own
  TableSchema<Material> material;
  TableSchema<DlvoParams> dlvo;
  TableSchema<Species> species;
  TableSchema<SizeDistribution> distribution;
};

// [fluid] concentration: "domain" (evolving domain average) or a fixed C_KD.
Field<Scenario> concentration_field() {
  const Range r = in(0, 0.55);
  return {.key = "concentration",
          .type = "string or float",
          .unit = "1",
          .range = "\"domain\" or " + r.text(),
          .meaning = "solids fraction C in Krieger-Dougherty: domain average or a fixed value",
          .read =
              [r](const toml::node& n, Scenario& s, const Complain& c) {
                if (n.value<std::string>() == "domain") return s.fixed_concentration.reset();
                double v = 0;
                if (!read_scalar(n, v, r, "1").empty())
                  return c(n, "", fmt::format("expected \"domain\" or a value in {} (dimensionless)", r.text()));
                s.fixed_concentration = v;
              },
          .write =
              [](const Scenario& s) {
                return s.fixed_concentration ? toml_text(*s.fixed_concentration) : toml_text(std::string("domain"));
              },
          .reset = [](Scenario& s) { s.fixed_concentration.reset(); }};
}

// [[species]] radius: shorthand for distribution = { kind = "mono", radius = ... }.
Field<Species> radius_shorthand() {
  Field<SizeDistribution> f = field("radius", &SizeDistribution::radius, "m", positive, "");
  return {.key = "radius",
          .type = "float",
          .unit = "m",
          .range = positive.text(),
          .meaning = "particle radius; shorthand for distribution = { kind = \"mono\", radius = ... }",
          .read =
              [read = f.read](const toml::node& n, Species& sp, const Complain& c) {
                sp.distribution.kind = "mono";
                read(n, sp.distribution, c);
              },
          .reset = [](Species& sp) { sp.distribution = {}; },
          .default_text = "none (give radius or distribution)"};
}

Schema make_schema() {
  using S = Scenario;
  using D = SizeDistribution;
  const auto kind_is = [](std::string_view k) { return [k](const D& d) { return d.kind == k; }; };
  const auto piston_on = [](const S& s) { return s.piston_mode != "none"; };
  const std::string_view on_text = "mode = \"darcy\" or \"massive\"";
  Schema sc;
  sc.tables = {
      {"run",
       {{field("duration", &S::duration, "s", positive, "simulated time"),
         field("seed", &S::seed, "1", non_negative, "random seed (insertion)"),
         field("output", &S::output, "output directory").default_note("auto: output/<scenario file stem>")}}},
      {"domain",
       {{field("width", &S::width, "m", positive, "box width W; the box is [0,W]^2 x [0,inf)"),
         field("height", &S::height, "m", positive, "initial suspension height L0 (insertion height)"),
         choice("lateral", &S::lateral, {"walls", "periodic"}, "side boundaries"),
         field("side_wall_friction", &S::side_wall_friction, "1", non_negative,
               "friction coefficient of the side walls; 0 = frictionless (eq. 9)")}}},
      {"fluid",
       {{field("density", &S::fluid_density, "kg/m^3", non_negative, "fluid density rho_f"),
         field("viscosity", &S::viscosity, "Pa s", non_negative, "fluid viscosity mu0"),
         choice("viscosity_model", &S::viscosity_model, {"krieger-dougherty", "constant"}, "mu(C) (PHYSICS §7)"),
         concentration_field(),
         field("concentration_cap", &S::concentration_cap, "1", in(0, 0.6, "()"), "upper bound on C in mu(C)"),
         field("velocity_z", &S::fluid_velocity_z, "m/s", any_value, "vertical fluid velocity v_l")}}},
      {"gravity",
       {{field("g", &S::g, "m/s^2", non_negative, "gravitational acceleration"),
         field("buoyancy", &S::buoyancy, "weight reduced by the displaced fluid (erratum E2)"),
         field("tilt", &S::tilt, "rad", Range{-units::pi / 2, units::pi / 2, "[]", "[-pi/2, pi/2]"},
               "rotation of gravity about the y axis (incline tests)")}}},
      {"material", {}},
      {"species", {}},
      {"insertion",
       {{choice("mode", &S::insertion_mode, {"random", "file", "column"}, "initial positions (PHYSICS §8, §11)"),
         field("file", &S::insertion_file, "CSV x,y,z,radius[,species], relative to the scenario file")
             .when([](const S& s) { return s.insertion_mode == "file"; }, "mode = \"file\"", true)
             .default_note("none"),
         field("gap", &S::gap, "m", positive, "random: minimum surface gap g_min; column: gap g0")
             .default_note("auto: 1e-3 r_min (random, file), 1e-3 m (column)"),
         field("count", &S::column_count, "1", in(1, 1e6, "[]"), "column: number of particles"),
         field("max_attempts", &S::max_attempts, "1", in(1, inf, "[)"), "random: total rejection attempts")}}},
      {"contact",
       {{choice("hertz", &S::hertz, {"standard", "paper"}, "Hertz stiffness; \"paper\" is sqrt(2) stiffer (E1)"),
         field("switch_band", &S::switch_band, "1", non_negative, "loading/unloading dead band v_h/v_t; 0 = literal"),
         field("chatter_guard", &S::chatter_guard, "1", non_negative,
               "dead band at least this times the kick (1-B) f_el dt/m* of one switch (5 brings softened beds to rest); 0 = off"),
         field("tangential_damping", &S::tangential_damping, "1", non_negative, "tangential damping ratio zeta_t"),
         choice("friction_model", &S::friction_model, {"spring", "regularized"}, "friction law (PHYSICS §6)"),
         field("regularization_velocity", &S::regularization_velocity, "m/s", positive,
               "v_eps of the regularized friction law")}}},
      {"walls",
       {{field("bottom_friction", &S::bottom_friction, "1", non_negative, "friction coefficient at the floor")
             .default_note("auto: [material] friction"),
         field("bottom_adhesion", &S::bottom_adhesion, "N/m", non_negative, "K_ad at the floor")
             .default_note("auto: [material] adhesion"),
         field("rigid", &S::rigid_walls, "rigid walls: E*_wall = E/(1-nu^2)")}}},
      {"time_step",
       {{choice("mode", &S::dt_mode, {"adaptive", "fixed"}, "time step control (PHYSICS §9)"),
         field("value", &S::dt_value, "s", positive, "the fixed time step")
             .when([](const S& s) { return s.dt_mode == "fixed"; }, "mode = \"fixed\"", true)
             .default_note("none"),
         field("collision_fraction", &S::collision_fraction, "1", in(0, 1, "(]"), "k_c: dt_coll = k_c t_c"),
         field("stiffness_fraction", &S::stiffness_fraction, "1", in(0, 1.4, "(]"), "c_s of dt_stat"),
         field("drag_fraction", &S::drag_fraction, "1", in(0, 1, "(]"), "dt_drag / tau_min"),
         field("max_growth", &S::max_growth, "1", in(0, 1), "largest relative rise of dt per step"),
         field("exact_drag", &S::exact_drag, "exact exponential drag update")}}},
      {"neighbor", {{field("skin", &S::skin, "m", positive, "Verlet skin").default_note("auto: 0.2 d_max")}}},
      {"output",
       {{field("timeseries_interval", &S::timeseries_interval, "s", positive, "time-series sampling interval"),
         field("snapshot_interval", &S::snapshot_interval, "s", non_negative, "snapshot interval; 0 = first and last"),
         field("track", &S::track, "1", non_negative, "ids of particles whose trajectories are written"),
         field("track_interval", &S::track_interval, "s", positive, "trajectory sampling interval"),
         field("progress_interval", &S::progress_interval, "s", positive,
               "wall-clock seconds between progress lines"),
         field("checkpoint_interval", &S::checkpoint_interval, "s", positive,
               "wall-clock seconds between checkpoints (also written at the end and on SIGINT/SIGTERM)"),
         field("max_overlap", &S::max_overlap, "1", positive,
               "fault: stop when an overlap exceeds this fraction of the smaller radius"),
         field("profile_times", &S::profile_times, "s", non_negative,
               "times of the profiles (profiles/profile_<t>.csv); one is also written at the end"),
         field("profile_bins", &S::profile_bins, "1", in(1, 1e5), "slabs of a profile over the packing height")}}},
      {"piston",
       {{choice("mode", &S::piston_mode, {"none", "darcy", "massive"},
                "piston at constant pressure (PHYSICS §8): none, massless Darcy law, or with mass"),
         field("pressure", &S::piston_pressure, "Pa", non_negative, "piston pressure P_press").when(piston_on, on_text),
         field("outlet_pressure", &S::outlet_pressure, "Pa", any_value, "pressure P0 below the filter")
             .when(piston_on, on_text),
         field("start_height", &S::piston_start, "m", positive, "initial piston height z_p(0)")
             .when(piston_on, on_text)
             .default_note("auto: [domain] height"),
         field("filter_resistance", &S::filter_resistance, "1/m", non_negative,
               "filter resistance R_m = h_f/k_f; excludes filter_thickness").when(piston_on, on_text),
         field("filter_thickness", &S::filter_thickness, "m", positive,
               "filter thickness h_f (with filter_permeability: R_m = h_f/k_f)")
             .when([](const S& s) { return s.piston_mode != "none" && s.filter_thickness > 0; }, on_text)
             .default_note("none"),
         field("filter_permeability", &S::filter_permeability, "m^2", positive, "filter permeability k_f")
             .when([](const S& s) { return s.piston_mode != "none" && s.filter_thickness > 0; }, on_text)
             .default_note("none"),
         field("friction", &S::piston_friction, "1", non_negative, "friction coefficient of the piston face")
             .when(piston_on, on_text)
             .default_note("auto: [material] friction"),
         field("mass", &S::piston_mass, "kg", positive, "piston mass M_p")
             .when([](const S& s) { return s.piston_mode == "massive"; }, "mode = \"massive\"", true)
             .default_note("none"),
         field("cake_interval", &S::cake_interval, "1", in(1, 1e9), "steps between updates of the cake in R_tot")
             .when(piston_on, on_text)}}},
  };
  sc.material = {
      {field("density", &Material::density, "kg/m^3", positive, "particle density rho_p"),
       field("youngs_modulus", &Material::youngs_modulus, "Pa", positive, "Young's modulus E"),
       field("poisson_ratio", &Material::poisson_ratio, "1", in(0, 0.5, "[)"), "Poisson's ratio nu"),
       field("restitution_energy", &Material::restitution_energy, "1", in(0, 1, "(]"),
             "energy restitution B per collision (eq. 3)"),
       field("friction", &Material::friction, "1", non_negative, "generalized friction coefficient k_fr"),
       field("adhesion", &Material::adhesion, "N/m", non_negative, "adhesion coefficient K_ad; F_ad = K_ad R_ad")
           .written_if([](const Material& m) { return !m.dlvo; })},
      {{"dlvo", "table: DLVO parameters; adhesion is computed from them (PHYSICS §5); excludes adhesion"}}};
  sc.dlvo = {{
      field("hamaker", &DlvoParams::hamaker, "J", positive, "Hamaker constant A"),
      field("separation", &DlvoParams::separation, "m", positive, "contact separation H0"),
      field("valence", &DlvoParams::valence, "1", positive, "ion valence z (symmetric z:z electrolyte)"),
      field("surface_potential", &DlvoParams::surface_potential, "V", any_value, "surface potential psi0"),
      field("temperature", &DlvoParams::temperature, "K", positive, "temperature T"),
      field("salt_concentration", &DlvoParams::salt_concentration, "mol/L", positive, "salt concentration c"),
      field("permittivity", &DlvoParams::permittivity, "1", positive, "relative permittivity eps"),
      choice("form", &DlvoParams::form, {"consistent", "literal"}, "consistent Derjaguin form or eq. (4) as printed"),
  }};
  sc.species = {
      {field("name", &Species::name, "species name (CSV species column, output)").default_note("auto: species<i>"),
       radius_shorthand(),
       field("volume_fraction", &Species::volume_fraction, "1", in(0, packing_limit, "()"),
             "solids fraction of the box W^2 L0; excludes count")
           .written_if([](const Species& sp) { return sp.count == 0 && sp.volume_fraction > 0; })
           .default_note("none (random: give it or count)"),
       field("count", &Species::count, "1", in(1, inf, "[)"), "number of particles; excludes volume_fraction")
           .written_if([](const Species& sp) { return sp.count > 0; })
           .default_note("none (random: give it or volume_fraction)")},
      {{"distribution", "inline table: size distribution (keys below); excludes radius"},
       {"material", "inline table: any [material] key, overriding the global material for this species"}}};
  sc.distribution = {{
      choice("kind", &D::kind, {"mono", "discrete", "lognormal"}, "size distribution"),
      field("radius", &D::radius, "m", positive, "radius of every particle")
          .when(kind_is("mono"), "kind = \"mono\"", true),
      field("radii", &D::radii, "m", positive, "the radii").when(kind_is("discrete"), "kind = \"discrete\"", true),
      field("fractions", &D::fractions, "1", in(0, 1), "volume fraction of each radius, summing to 1")
          .when(kind_is("discrete"), "kind = \"discrete\"", true),
      field("median", &D::median, "m", positive, "median radius")
          .when(kind_is("lognormal"), "kind = \"lognormal\"", true),
      field("sigma_ln", &D::sigma_ln, "1", non_negative, "standard deviation of ln r")
          .when(kind_is("lognormal"), "kind = \"lognormal\""),
      field("min_factor", &D::min_factor, "1", in(0, 1, "(]"), "lower truncation / median")
          .when(kind_is("lognormal"), "kind = \"lognormal\""),
      field("max_factor", &D::max_factor, "1", in(1, inf, "[)"), "upper truncation / median")
          .when(kind_is("lognormal"), "kind = \"lognormal\""),
  }};
  return sc;
}

const Schema& schema() {
  static const Schema sc = make_schema();
  return sc;
}

// What a key takes, in words: "a float in (0, inf) (s)", "a string", "one of ...".
template <class T>
std::string expectation(const Field<T>& f) {
  if (f.range.starts_with("one of")) return f.range;
  if (f.type == "string" || f.type == "boolean") return fmt::format("a {}", f.type);
  return fmt::format("{} {} {} ({})", f.type.starts_with("array") ? "an" : "a", f.type,
                     f.type.starts_with("array") ? f.range : "in " + f.range, unit_text(f.unit));
}

template <class T>
void read_table(const toml::table& tbl, const std::string& label, const TableSchema<T>& ts, T& out, Issues& is) {
  std::vector<std::string_view> known;
  for (const auto& f : ts.fields) known.push_back(f.key);
  for (const auto& sub : ts.subtables) known.push_back(sub.first);
  for (auto&& [key, node] : tbl) {
    const auto f = std::find_if(ts.fields.begin(), ts.fields.end(), [&](const auto& f) { return f.key == key.str(); });
    if (f != ts.fields.end()) {
      f->read(node, out, [&](const toml::node& at, std::string_view suffix, std::string_view what) {
        is.error(&at, fmt::format("{}{} = {}: {}", subject(label, key.str()), suffix, show(at), what));
      });
    } else if (std::find(known.begin(), known.end(), key.str()) == known.end()) {
      is.error(key.source(), fmt::format("{}: unknown key; {}", subject(label, key.str()), suggest(key.str(), known)));
    }
  }
  for (const auto& f : ts.fields) {
    if (f.relevant_text.empty()) continue;
    const toml::node* given = tbl.get(f.key);
    if (given && !f.relevant(out)) {
      is.warn(given, fmt::format("{} = {}: ignored unless {}", subject(label, f.key), show(*given), f.relevant_text));
      f.reset(out);
    } else if (!given && f.required && f.relevant(out)) {
      is.error(&tbl, fmt::format("{}: missing; required when {}: expected {}", subject(label, f.key), f.relevant_text,
                                 expectation(f)));
    }
  }
}

const toml::table* sub_table(const toml::node& n, const std::string& label, std::string_view key, Issues& is) {
  if (const auto* t = n.as_table()) return t;
  is.error(&n, fmt::format("{} = {}: expected a table", subject(label, key), show(n)));
  return nullptr;
}

void contradiction(Issues& is, const toml::table& t, const std::string& label, std::string_view first,
                   std::string_view second) {
  is.error(t.get(second), fmt::format("{} = {}: contradicts {}; give one of them", subject(label, second),
                                      show(*t.get(second)), first));
}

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
  if (d.kind != "discrete" || !at || !t.contains("radii")) return;
  const double sum = std::accumulate(d.fractions.begin(), d.fractions.end(), 0.0);
  if (d.radii.empty() || d.radii.size() != d.fractions.size())
    is.error(at, fmt::format("{} = {}: expected one fraction per radius ({} radii)", subject(label, "fractions"),
                             show(*at), d.radii.size()));
  else if (std::abs(sum - 1) > fraction_tolerance)
    is.error(at, fmt::format("{} = {}: fractions sum to {}; expected a sum of 1 (within {})",
                             subject(label, "fractions"), show(*at), sum, fraction_tolerance));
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
    if (const toml::node* d = t.get("distribution")) {
      if (t.contains("radius")) contradiction(is, t, label, "radius", "distribution");
      if (const auto* dt = sub_table(*d, label, "distribution", is)) {
        read_table(*dt, label + ".distribution", sc.distribution, sp.distribution, is);
        check_discrete(*dt, label + ".distribution", sp.distribution, is);
      }
    }
    if (const toml::node* m = t.get("material"))
      if (const auto* mt = sub_table(*m, label, "material", is))
        read_material(*mt, label + ".material", sp.material, is);
    if (t.contains("volume_fraction") && t.contains("count")) contradiction(is, t, label, "volume_fraction", "count");
    s.species.push_back(std::move(sp));
  }
}

// Smallest and largest radius a distribution can produce [m].
std::pair<double, double> radius_bounds(const SizeDistribution& d) {
  if (d.kind == "discrete" && !d.radii.empty()) {
    const auto [lo, hi] = std::minmax_element(d.radii.begin(), d.radii.end());
    return {*lo, *hi};
  }
  if (d.kind == "lognormal") return {d.min_factor * d.median, d.max_factor * d.median};
  return {d.radius, d.radius};
}

// Mean particle volume [m^3]: discrete fractions are by volume, lognormal is number-weighted and truncated.
double mean_volume(const SizeDistribution& d) {
  const auto volume = [](double r) { return 4.0 / 3.0 * units::pi * r * r * r; };
  if (d.kind == "discrete") {
    double inverse = 0;  // sum f_k / V_k = particles per unit solids volume
    for (std::size_t k = 0; k < std::min(d.radii.size(), d.fractions.size()); ++k)
      inverse += d.fractions[k] / volume(d.radii[k]);
    return inverse > 0 ? 1 / inverse : volume(radius_bounds(d).second);
  }
  if (d.kind != "lognormal" || d.sigma_ln == 0) return volume(d.kind == "lognormal" ? d.median : d.radius);
  const int steps = 400;  // midpoint rule in ln r
  const double a = std::log(d.min_factor), b = std::log(d.max_factor), h = (b - a) / steps;
  double weight = 0, moment = 0;
  for (int k = 0; k < steps; ++k) {
    const double x = a + (k + 0.5) * h, w = std::exp(-0.5 * x * x / (d.sigma_ln * d.sigma_ln));
    weight += w;
    moment += w * volume(d.median * std::exp(x));
  }
  return weight > 0 ? moment / weight : volume(d.median);  // a very narrow distribution underflows: it is mono
}

// Checks that span keys and tables, then the load-time defaults (gap, skin, output, floor friction/adhesion).
void check_and_resolve(const toml::table& root, Scenario& s, Issues& is) {
  const bool random = s.insertion_mode == "random", column = s.insertion_mode == "column";
  const toml::array* list = root.at_path("species").as_array();
  const toml::node* mode_at = root.at_path("insertion.mode").node();
  std::vector<double> radii;  // radii that will be inserted, bounds only
  if (!random && !column) {
    const toml::node* at = root.at_path("insertion.file").node();
    std::error_code ec;
    const fs::path p =
        fs::absolute((at && from_set(at->source()) ? fs::path() : fs::path(is.source).parent_path()) / s.insertion_file,
                     ec)
            .lexically_normal();
    if (!s.insertion_file.empty() && !fs::is_regular_file(p, ec)) {
      is.error(at, fmt::format("[insertion] file = {}: no such file ({})", show(*at), p.string()));
    } else if (!s.insertion_file.empty()) {
      s.insertion_file = p.string();
      // The rows that parse give the radii; malformed rows are reported (with their line numbers) when the
      // particles are built, so here only an empty file is an error.
      const io::ParticleCsvParse csv = io::parse_particle_csv(p);
      radii = csv.particles.radius;
      if (csv.rows == 0)
        is.error(at, fmt::format("[insertion] file = {}: no particle rows x,y,z,radius[,species]", show(*at)));
    }
  } else if (s.species.empty()) {
    is.error(mode_at, fmt::format("[insertion] mode = \"{}\": needs at least one [[species]] entry", s.insertion_mode));
  }
  double total = 0;  // solids fraction of the box W^2 L0
  const toml::node* total_at = nullptr;
  const std::size_t checked = random ? s.species.size() : column ? std::min<std::size_t>(1, s.species.size()) : 0;
  for (std::size_t i = 0; i < checked && list; ++i) {
    const toml::table& t = *list->get(i)->as_table();
    const Species& sp = s.species[i];
    const std::string label = fmt::format("species.{}", i);
    const std::string_view size_key = t.contains("distribution") ? "distribution" : "radius";
    if (!t.contains(size_key)) {
      is.error(&t, fmt::format("[{}] radius: missing; give radius or distribution (m)", label));
      continue;
    }
    const double d_max = 2 * radius_bounds(sp.distribution).second;
    radii.push_back(radius_bounds(sp.distribution).first);
    radii.push_back(d_max / 2);
    if (d_max >= s.width)
      is.error(t.get(size_key), fmt::format("{} = {}: particle diameter {:g} m does not fit in the box; expected a "
                                            "diameter below [domain] width = {:g} m",
                                            subject(label, size_key), show(*t.get(size_key)), d_max, s.width));
    if (column && sp.distribution.kind != "mono")
      is.error(t.get(size_key), fmt::format("[{}.distribution] kind = \"{}\": [insertion] mode = \"column\" needs a "
                                            "mono species 0; expected \"mono\"",
                                            label, sp.distribution.kind));
    if (!random) continue;
    if (!t.contains("volume_fraction") && !t.contains("count")) {
      is.error(&t, fmt::format("[{}] volume_fraction: missing; give volume_fraction or count", label));
      continue;
    }
    const double box = s.width * s.width * s.height, mean = mean_volume(sp.distribution);
    total += sp.count > 0 ? sp.count * mean / box : sp.volume_fraction;
    total_at = t.get(sp.count > 0 ? "count" : "volume_fraction");
    const double expected = sp.count > 0 ? static_cast<double>(sp.count) : sp.volume_fraction * box / mean;
    if (!(expected <= max_particles))
      is.error(total_at, fmt::format("[{}] {}: gives {:.3g} particles; expected at most {:.0e} particles per species "
                                     "(a larger system needs MPI)",
                                     label, sp.count > 0 ? "count" : "volume_fraction", expected, max_particles));
  }
  if (total >= packing_limit)
    is.error(total_at, fmt::format("[species] volume_fraction: total solids fraction {:.3g} of the box cannot fit; "
                                   "expected a sum below {} (random close packing)",
                                   total, packing_limit));
  else if (total > insertion_warning)
    is.warn(total_at, fmt::format("[species] volume_fraction: total solids fraction {:.3g} > {}; random insertion "
                                  "may fail to place every particle",
                                  total, insertion_warning));

  const double r_min = radii.empty() ? SizeDistribution{}.radius : *std::min_element(radii.begin(), radii.end());
  const double r_max = radii.empty() ? SizeDistribution{}.radius : *std::max_element(radii.begin(), radii.end());
  if (!root.at_path("run.output")) s.output = (fs::path("output") / fs::path(is.source).stem()).string();
  if (s.gap < 0) s.gap = column ? 1e-3 : 1e-3 * r_min;
  if (s.skin < 0) s.skin = 0.2 * 2 * r_max;
  if (s.bottom_friction < 0) s.bottom_friction = s.material.friction;
  if (s.bottom_adhesion < 0) s.bottom_adhesion = s.material.adhesion;
  if (s.piston_mode != "none") {
    if (s.piston_start < 0) s.piston_start = s.height;
    if (s.piston_friction < 0) s.piston_friction = s.material.friction;
    const toml::table* pt = root.get_as<toml::table>("piston");
    const toml::node* thickness = pt ? pt->get("filter_thickness") : nullptr;
    const toml::node* permeability = pt ? pt->get("filter_permeability") : nullptr;
    if (thickness && pt->contains("filter_resistance")) contradiction(is, *pt, "piston", "filter_resistance", "filter_thickness");
    if ((thickness != nullptr) != (permeability != nullptr))
      is.error(thickness ? thickness : permeability,
               "[piston] filter_thickness and filter_permeability: give both (R_m = h_f/k_f) or neither");
    else if (thickness && s.filter_permeability > 0)
      s.filter_resistance = s.filter_thickness / s.filter_permeability;
    s.filter_thickness = s.filter_permeability = 0;  // resolved into filter_resistance
    if (s.piston_start <= 2 * r_max)
      is.error(pt ? pt->get("start_height") : nullptr,
               fmt::format("[piston] start_height = {:g}: the piston must start above the particles; expected a height "
                           "above 2 r_max = {:g} m",
                           s.piston_start, 2 * r_max));
  }
  for (std::size_t k = 0; k < s.profile_times.size(); ++k)
    if (k > 0 && s.profile_times[k] <= s.profile_times[k - 1])
      is.error(root.at_path("output.profile_times").node(),
               fmt::format("[output] profile_times: expected increasing times; entry {} ({:g} s) follows {:g} s", k,
                           s.profile_times[k], s.profile_times[k - 1]));
}

Scenario read_scenario(const toml::table& root, Issues& is) {
  const Schema& sc = schema();
  Scenario s;
  s.source_file = is.source;
  std::vector<std::string_view> names;
  for (const auto& table : sc.tables) names.push_back(table.first);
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

template <class T>
std::vector<std::pair<std::string_view, std::string>> written(const TableSchema<T>& ts, const T& t) {
  std::vector<std::pair<std::string_view, std::string>> items;
  for (const auto& f : ts.fields)
    if (f.write && (!f.relevant || f.relevant(t))) items.emplace_back(f.key, f.write(t));
  return items;
}

template <class T>
std::string write_block(std::string_view header, const TableSchema<T>& ts, const T& t) {
  std::string out = fmt::format("\n{}\n", header);
  for (const auto& [key, text] : written(ts, t)) {
    const auto f = std::find_if(ts.fields.begin(), ts.fields.end(), [&](const auto& f) { return f.key == key; });
    out += f->unit.empty() || f->unit == "1" ? fmt::format("{} = {}\n", key, text)
                                             : fmt::format("{} = {}  # [{}]\n", key, text, f->unit);
  }
  return out;
}

template <class T>
std::string write_inline(const TableSchema<T>& ts, const T& t,
                         std::vector<std::pair<std::string_view, std::string>> extra = {}) {
  std::vector<std::string> items;
  for (const auto& [key, text] : written(ts, t)) items.push_back(fmt::format("{} = {}", key, text));
  for (const auto& [key, text] : extra) items.push_back(fmt::format("{} = {}", key, text));
  return fmt::format("{{ {} }}", fmt::join(items, ", "));
}

std::string material_inline(const Material& m) {
  if (!m.dlvo) return write_inline(schema().material, m);
  return write_inline(schema().material, m, {{"dlvo", write_inline(schema().dlvo, *m.dlvo)}});
}

std::string cell(std::string text) {
  for (std::size_t p = text.find('|'); p != std::string::npos; p = text.find('|', p + 2)) text.replace(p, 1, "\\|");
  return text;
}

template <class T>
std::string reference_rows(const std::string& prefix, const TableSchema<T>& ts) {
  const T defaults{};
  std::string out;
  for (const auto& f : ts.fields) {
    const std::string def = !f.default_text.empty() ? std::string(f.default_text) : f.write ? f.write(defaults) : "–";
    const std::string meaning =
        f.relevant_text.empty() ? std::string(f.meaning) : fmt::format("{} (used when {})", f.meaning, f.relevant_text);
    out += fmt::format("| `{}{}` | {} | {} | {} | {} | {} |\n", prefix, f.key, f.type, f.unit.empty() ? "–" : f.unit,
                       cell(def), cell(f.range), cell(meaning));
  }
  for (const auto& [key, meaning] : ts.subtables)
    out += fmt::format("| `{}{}` | table | – | – | – | {} |\n", prefix, key, cell(std::string(meaning)));
  return out;
}

}  // namespace

LoadResult load_scenario_string(std::string_view toml_text_in, const std::string& source_name,
                                const std::vector<std::string>& overrides) {
  toml::table root;
  try {
    root = toml::parse(toml_text_in, source_name);
  } catch (const toml::parse_error& e) {
    throw InputError(
        fmt::format("{}:{}:{}: {}", source_name, e.source().begin.line, e.source().begin.column, e.description()));
  }
  Issues is{.source = source_name};
  for (const auto& o : overrides) apply_override(root, o, is);
  Scenario s = read_scenario(root, is);
  if (!is.errors.empty()) throw InputError(Issues::sorted(std::move(is.errors)));
  return {std::move(s), Issues::sorted(std::move(is.warnings))};
}

LoadResult load_scenario(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec))
    throw InputError(fmt::format("{}: cannot read the scenario file: no such file", path));
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw InputError(fmt::format("{}: cannot read the scenario file", path));
  return load_scenario_string(text.str(), path, overrides);
}

std::string to_resolved_toml(const Scenario& s) {
  const Schema& sc = schema();
  std::string out = fmt::format("# sedem scenario, every default resolved{}\n",
                                s.source_file.empty() ? "" : " (from " + s.source_file + ")");
  for (const auto& [name, table] : sc.tables) {
    if (name == "material") {
      out += write_block("[material]", sc.material, s.material);
      if (s.material.dlvo) out += write_block("[material.dlvo]", sc.dlvo, *s.material.dlvo);
    } else if (name == "species") {
      for (const auto& sp : s.species) {
        out += write_block("[[species]]", sc.species, sp);
        out += "distribution = " + write_inline(sc.distribution, sp.distribution) + "\n";
        if (material_inline(sp.material) != material_inline(s.material))
          out += "material = " + material_inline(sp.material) + "\n";
      }
    } else {
      out += write_block("[" + name + "]", table, s);
    }
  }
  return out;
}

std::string scenario_reference_markdown() {
  const Schema& sc = schema();
  std::string out =
      "| key | type | unit | default | allowed range | meaning |\n"
      "|---|---|---|---|---|---|\n";
  for (const auto& [name, table] : sc.tables) {
    if (name == "material") {
      out += reference_rows("material.", sc.material) + reference_rows("material.dlvo.", sc.dlvo);
    } else if (name == "species") {
      out += reference_rows("species[].", sc.species) + reference_rows("species[].distribution.", sc.distribution);
    } else {
      out += reference_rows(name + ".", table);
    }
  }
  return out;
}

}  // namespace sedem
