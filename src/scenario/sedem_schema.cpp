// The sedem schema: one entry per scenario key with its type, unit, range, default and meaning (the key
// definitions behind the loader, the resolved writer and the parameter reference).
#include "scenario/sedem_schema.hpp"

#include <algorithm>
#include <cctype>
#include <string_view>

#include "core/units.hpp"

namespace sedem::loader_detail {
namespace {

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

// A diameter key beside a radius key: the value (or each value) is halved into the radius member; input only (the
// resolved scenario writes the radius key).
template <class T, class M>
Field<T> diameter_field(std::string_view key, M T::*member, std::string_view meaning) {
  Field<T> f = field(key, member, "m", positive, meaning);
  f.read = [member](const toml::node& n, T& t, const Complain& c) {
    M value{};
    read_value(n, value, positive, "m", c);
    if constexpr (is_vector<M>::value) {
      for (double& v : value) v *= 0.5;
    } else {
      value *= 0.5;
    }
    t.*member = value;
  };
  f.write = {};
  return f;
}

// [[species]] radius or diameter: shorthand for distribution = { kind = "mono", radius = ... }.
Field<Species> size_shorthand(std::string_view key) {
  const bool is_radius = key == "radius";
  Field<SizeDistribution> f = is_radius ? field("radius", &SizeDistribution::radius, "m", positive, "")
                                        : diameter_field("diameter", &SizeDistribution::radius, "");
  return {.key = key,
          .type = "float",
          .unit = "m",
          .range = positive.text(),
          .meaning = is_radius ? "particle radius; shorthand for distribution = { kind = \"mono\", radius = ... }"
                               : "particle diameter; shorthand for distribution = { kind = \"mono\", diameter = ... }",
          .read =
              [read = f.read](const toml::node& n, Species& sp, const Complain& c) {
                sp.distribution.kind = "mono";
                read(n, sp.distribution, c);
              },
          .reset = [](Species& sp) { sp.distribution = {}; },
          .default_text = is_radius ? "none (give radius, diameter or distribution)" : "none"};
}

// [[species]] name: written into CSV headers and file names, so restricted to [A-Za-z0-9_.-]+.
Field<Species> name_field() {
  Field<Species> f = field("name", &Species::name, "species name (CSV species column, output)");
  f.range = "letters, digits, '_', '.', '-'";
  f.read = [](const toml::node& n, Species& sp, const Complain& c) {
    const auto* str = n.as_string();
    if (!str) return c(n, "", "expected a string");
    const std::string& v = str->get();
    const bool ok = !v.empty() && v.size() <= 64 && std::all_of(v.begin(), v.end(), [](unsigned char ch) {
      return std::isalnum(ch) || ch == '_' || ch == '.' || ch == '-';
    });
    if (!ok) return c(n, "", "expected 1 to 64 letters, digits, '_', '.' or '-' (the name heads CSV columns)");
    sp.name = v;
  };
  return std::move(f).default_note("auto: species<i>");
}

Schema make_schema() {
  using S = Scenario;
  using D = SizeDistribution;
  const auto kind_is = [](std::string_view k) { return [k](const D& d) { return d.kind == k; }; };
  const auto piston_on = [](const S& s) { return s.piston_mode != "none"; };
  const std::string_view on_text = "mode = \"darcy\" or \"massive\"";
  const auto feed_on = [](const S& s) { return s.feed_rate > 0 || s.feed_filtration; };
  const auto rotation_on = [](const S& s) { return s.rotation; };
  const auto column_on = [](const S& s) { return s.fluid_coupling == "column"; };
  const std::string_view column_text = "coupling = \"column\"";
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
         field("velocity_z", &S::fluid_velocity_z, "m/s", any_value,
               "vertical fluid velocity v_l; with coupling = \"column\" the net superficial flux J through a "
               "permeable floor (up > 0; 0: a closed column; the piston's speed under a piston)"),
         choice("coupling", &S::fluid_coupling, {"paper", "column"},
                "how the fluid acts: the paper's Stokes drag with mu(C) of the domain average (PHYSICS §7), or a 1D "
                "two-phase column on slabs: continuity, a dense drag correlation, the pressure gradient's buoyancy "
                "and seepage force (MODEL.md §17)")
             .written_if(column_on),
         field("slab_height", &S::slab_height, "m", positive,
               "height of the column's slabs (phi, fluxes, pressure); at least 2 r_max")
             .when(column_on, column_text)
             .default_note("auto: 3 d_max"),
         choice("drag_correlation", &S::drag_correlation, {"beetstra", "di-felice"},
                "dense drag of the column: Beetstra, van der Hoef & Kuipers (2007), exact Stokes when dilute, "
                "Carman-Kozeny when packed; or Di Felice (1994), Richardson-Zaki's hindered settling")
             .when(column_on, column_text)}}},
      {"gravity",
       {{field("g", &S::g, "m/s^2", non_negative, "gravitational acceleration"),
         field("buoyancy", &S::buoyancy, "weight reduced by the displaced fluid (erratum E2)"),
         field("tilt", &S::tilt, "rad", Range{-units::pi / 2, units::pi / 2, "[]", "[-pi/2, pi/2]"},
               "rotation of gravity about the y axis (incline tests)")}}},
      {"material", {}},
      {"species", {}},
      {"insertion",
       {{choice("mode", &S::insertion_mode, {"random", "file", "column", "dense"},
                "initial positions (PHYSICS §8, §11); \"dense\": random positions, radii grown with an overlap "
                "relaxation to no overlap (C up to 0.6)"),
         field("file", &S::insertion_file,
               "CSV with columns x, y, z, radius and optionally species, found by header name (a run's "
               "particles_final.csv works), relative to the scenario file")
             .when([](const S& s) { return s.insertion_mode == "file"; }, "mode = \"file\"", true)
             .default_note("none"),
         field("gap", &S::gap, "m", positive,
               "random: minimum surface gap g_min; column: gap g0; dense: the gap the relaxation aims at (it keeps at "
               "least half of it)")
             .default_note("auto: 1e-3 r_min (random, file, dense), 1e-3 m (column)"),
         field("count", &S::column_count, "1", in(1, 1e6, "[]"), "column: number of particles"),
         field("max_attempts", &S::max_attempts, "1", in(1, inf, "[)"), "random: total rejection attempts"),
         field("max_sweeps", &S::max_sweeps, "1", in(1, 1e9), "dense: relaxation sweeps before giving up")
             .when([](const S& s) { return s.insertion_mode == "dense"; }, "mode = \"dense\"")}}},
      {"contact",
       {{choice("hertz", &S::hertz, {"standard", "paper"}, "Hertz stiffness; \"paper\" is sqrt(2) stiffer (E1)"),
         field("switch_band", &S::switch_band, "1", non_negative, "loading/unloading dead band v_h/v_t; 0 = literal"),
         field(
             "chatter_guard", &S::chatter_guard, "1", non_negative,
             "dead band at least this times the kick (1-B) f_el dt/m* of one switch (5 brings softened beds to rest); 0 = off"),
         field("tangential_damping", &S::tangential_damping, "1", non_negative, "tangential damping ratio zeta_t"),
         choice(
             "friction_model", &S::friction_model, {"spring", "regularized"},
             "friction law (PHYSICS §6): the Cundall-Strack spring, or the research option -F_max v_t/sqrt(v_t^2 + "
             "v_eps^2), which with a small regularization_velocity is the paper's sign law (6) (it creeps at ~v_eps)"),
         field("regularization_velocity", &S::regularization_velocity, "m/s", positive,
               "v_eps of the regularized friction law"),
         choice("friction_cap", &S::friction_cap, {"elastic", "net", "thornton"},
                "normal force of the Coulomb cap F_max = k_fr x: f_el (PHYSICS §6), the net load max(f_el - F_ad, 0), "
                "or f_el + F_ad (Thornton's adhesion-aware sliding); research options of §15 E17"),
         field("rotation", &S::rotation,
               "rotating spheres (MODEL.md §16): omega, I = (2/5) m r^2, torques of the tangential force, the "
               "rotational drag 8 pi mu r^3 omega, rolling and twisting resistance; false: the paper's "
               "translation-only model")
             .written_if([](const S& s) { return s.rotation; }),
         choice("rolling_model", &S::rolling_model, {"epsd", "cdt"},
                "rolling resistance: the elastic-plastic spring-dashpot (Ai et al. 2011, type C) or the constant "
                "directional torque mu_r R* F_cap against the rolling velocity (type A)")
             .when(rotation_on, "rotation = true"),
         field("rolling_damping", &S::rolling_damping, "1", in(0, 1, "[]"),
               "damping ratio eta_r of the rolling and twisting dashpots (epsd): C = 2 eta_r sqrt(I_r k_r)")
             .when(rotation_on, "rotation = true")}}},
      {"walls",
       {{field("bottom_friction", &S::bottom_friction, "1", non_negative, "friction coefficient at the floor")
             .default_note("auto: [material] friction"),
         field("bottom_adhesion", &S::bottom_adhesion, "N/m", non_negative, "K_ad at the floor")
             .default_note("auto: [material] adhesion"),
         field("rigid", &S::rigid_walls, "rigid walls: E*_wall = E/(1-nu^2)")}}},
      {"time_step",
       {{choice("mode", &S::dt_mode, {"adaptive", "fixed", "paper"},
                "time step control (PHYSICS §9); \"paper\": the seed paper's rule dt = k_t r (25 pi^2 drho^2/(9 K^2 "
                "v_max))^(1/5), K = (2/3) E/(1-nu^2), which ignores the stiffening of loaded contacts: unstable by "
                "design (a research option, §15 E17)"),
         field("value", &S::dt_value, "s", positive, "the fixed time step")
             .when([](const S& s) { return s.dt_mode == "fixed"; }, "mode = \"fixed\"", true)
             .default_note("none"),
         field("paper_factor", &S::paper_factor, "1", in(0, 1, "()"),
               "k_t of the paper's rule (the paper: 0 < k_t < 1, no value given; 0.1 gives 2.3e-8 s at v_t for the "
               "seed parameters)")
             .when([](const S& s) { return s.dt_mode == "paper"; }, "mode = \"paper\""),
         field("collision_fraction", &S::collision_fraction, "1", in(0, 1, "(]"), "k_c: dt_coll = k_c t_c"),
         field("stiffness_fraction", &S::stiffness_fraction, "1", in(0, 1.4, "(]"), "c_s of dt_stat"),
         field("drag_fraction", &S::drag_fraction, "1", in(0, 1, "(]"), "dt_drag / tau_min"),
         field("max_growth", &S::max_growth, "1", in(0, 1), "largest relative rise of dt per step"),
         field("exact_drag", &S::exact_drag, "exact exponential drag update")}}},
      {"neighbor", {{field("skin", &S::skin, "m", positive, "Verlet skin").default_note("auto: 0.2 d_max")}}},
      {"feed",
       {{field("rate", &S::feed_rate, "m^3/s", non_negative,
               "suspension volume entering through the top per time (0: no feed); excludes filtration"),
         field("concentration", &S::feed_concentration, "1", in(0, 0.3, "(]"),
               "solids volume fraction of the fed suspension (random placement: up to 0.3)")
             .when(feed_on, "rate > 0 or filtration = true"),
         field("filtration", &S::feed_filtration,
               "feed at the piston's filtrate rate S |v_p| (a fed filter: the suspension replaces the filtrate)"),
         field("layer", &S::feed_layer, "m", positive,
               "thickness of the entry layer below the piston (or below [domain] height) where fed particles appear")
             .when(feed_on, "rate > 0 or filtration = true")
             .default_note("auto: 4 d_max")}}},
      {"output",
       {{field("timeseries_interval", &S::timeseries_interval, "s", in(1e-15, inf, "[)"),
               "time-series sampling interval (also at least 1e-9 of the duration)"),
         field("snapshot_interval", &S::snapshot_interval, "s", non_negative,
               "snapshot interval; 0 = first and last; else at least 1e-15 s and 1e-9 of the duration"),
         field("track", &S::track, "1", non_negative, "ids of particles whose trajectories are written"),
         field("track_interval", &S::track_interval, "s", in(1e-15, inf, "[)"),
               "trajectory sampling interval (also at least 1e-9 of the duration)"),
         field("progress_interval", &S::progress_interval, "s", positive, "wall-clock seconds between progress lines"),
         field("checkpoint_interval", &S::checkpoint_interval, "s", positive,
               "wall-clock seconds between checkpoints (the first after at most 30 s; also written at the end and on "
               "SIGINT/SIGTERM/SIGHUP)"),
         field("max_overlap", &S::max_overlap, "1", positive,
               "fault: stop when an overlap exceeds this fraction of the smaller radius"),
         field("profile_times", &S::profile_times, "s", non_negative,
               "times of the profiles (profiles/profile_<t>.csv); one is also written at the end"),
         field("profile_bins", &S::profile_bins, "1", in(1, 1e5), "slabs of a profile over the packing height"),
         field("contact_network", &S::contact_network,
               "at each snapshot also the contact network (snapshots/contacts_<k>.vtp: a line per contact with i, j, "
               "forces, overlap, state), the planes and the piston (snapshots/walls_<k>.vtp), both listed in "
               "contacts.pvd, and the Love-Weber stress of each particle in the snapshot"),
         field("h5part", &S::h5part,
               "the snapshot series also as one HDF5 file in the H5Part layout (snapshots.h5part: /Step#<k> with "
               "TimeValue [s], x, y, z and every point array of the snapshots), which ParaView's H5Part reader opens; "
               "written at the end of the run from snapshots/step_<k>.h5part")}}},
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
               "filter resistance R_m = h_f/k_f; excludes filter_thickness")
             .when(piston_on, on_text),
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
             .when(piston_on, on_text),
         field("ramp", &S::piston_ramp, "s", non_negative,
               "P_press changes linearly over this time: from 0 at the start of the run, or in a [[stage]] from the "
               "pressure at the stage's start (a stage's own: not carried to the next); 0 = at once")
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
           .written_if([](const Material& m) { return !m.dlvo; }),
       field("rolling_friction", &Material::rolling_friction, "1", non_negative,
             "rolling friction mu_r: rolling torque cap mu_r R* F_cap, k_r = 2.25 k_n mu_r^2 R*^2 (needs [contact] "
             "rotation = true)")
           .written_if([](const Material& m) { return m.rolling_friction > 0; }),
       field("twisting_friction", &Material::twisting_friction, "1", non_negative,
             "twisting friction mu_tw: twisting torque cap mu_tw R* F_cap, k_tw = 2.25 k_n mu_tw^2 R*^2 (needs "
             "[contact] rotation = true)")
           .written_if([](const Material& m) { return m.twisting_friction > 0; })},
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
      {name_field(),
       size_shorthand("radius"),
       size_shorthand("diameter"),
       field("volume_fraction", &Species::volume_fraction, "1", in(0, packing_limit, "()"),
             "solids fraction of the box W^2 L0; excludes count")
           .written_if([](const Species& sp) { return sp.count == 0 && sp.volume_fraction > 0; })
           .default_note("none (random: give it or count)"),
       field("count", &Species::count, "1", in(1, inf, "[)"), "number of particles; excludes volume_fraction")
           .written_if([](const Species& sp) { return sp.count > 0; })
           .default_note("none (random: give it or volume_fraction)")},
      {{"distribution", "inline table: size distribution (keys below); excludes radius"},
       {"material", "inline table: any [material] key, overriding the global material for this species"}}};
  const auto sized = [](const D& d) { return d.kind == "discrete" || d.kind == "table"; };
  const auto truncated = [](const D& d) { return d.kind == "lognormal" || d.kind == "rosin-rammler"; };
  const std::string_view sized_text = "kind = \"discrete\" or \"table\"";
  const std::string_view truncated_text = "kind = \"lognormal\" or \"rosin-rammler\"";
  sc.distribution = {{
      choice("kind", &D::kind, {"mono", "discrete", "lognormal", "table", "rosin-rammler"}, "size distribution"),
      choice("basis", &D::basis, {"volume", "number"},
             "what fractions, cumulative and median count: particle volume (Q3, mass) or number (Q0)")
          .when([](const D& d) { return d.kind != "mono"; }, "kind is not \"mono\"")
          .default_note("auto: \"number\" for lognormal, \"volume\" otherwise"),
      field("radius", &D::radius, "m", positive, "radius of every particle; excludes diameter")
          .when(kind_is("mono"), "kind = \"mono\""),
      diameter_field("diameter", &D::radius, "diameter of every particle; excludes radius")
          .when(kind_is("mono"), "kind = \"mono\"")
          .default_note("none"),
      field("radii", &D::radii, "m", positive, "the radii (discrete), the radii of the cumulative (table), increasing; "
            "excludes diameters")
          .when(sized, sized_text),
      diameter_field("diameters", &D::radii, "the diameters (discrete), the diameters of the cumulative (table), "
                     "increasing; excludes radii")
          .when(sized, sized_text)
          .default_note("none"),
      field("fractions", &D::fractions, "1", in(0, 1), "share of each radius by basis, summing to 1")
          .when(kind_is("discrete"), "kind = \"discrete\"", true),
      field("cumulative", &D::cumulative, "1", in(0, 1),
            "share by basis (Q3 or Q0) below each of the radii or diameters: 0 at the first, non-decreasing, 1 at the "
            "last; linear in the size between them")
          .when(kind_is("table"), "kind = \"table\"", true),
      field("median", &D::median, "m", positive, "median radius by basis; excludes median_diameter")
          .when(kind_is("lognormal"), "kind = \"lognormal\""),
      diameter_field("median_diameter", &D::median, "median diameter by basis; excludes median")
          .when(kind_is("lognormal"), "kind = \"lognormal\"")
          .default_note("none"),
      field("sigma_ln", &D::sigma_ln, "1", in(0, max_sigma_ln), "standard deviation of ln r (by number or by volume: "
            "the same sigma_ln)")
          .when(kind_is("lognormal"), "kind = \"lognormal\""),
      field("d63", &D::d63, "m", positive, "RRSB diameter d63.2: Q(d) = 1 - exp(-(d/d63)^n)")
          .when(kind_is("rosin-rammler"), "kind = \"rosin-rammler\"", true),
      field("n", &D::n, "1", in(0.1, 20), "RRSB uniformity exponent n")
          .when(kind_is("rosin-rammler"), "kind = \"rosin-rammler\""),
      field("min_factor", &D::min_factor, "1", in(0, 1, "(]"), "lower truncation / median (lognormal) or / d63")
          .when(truncated, truncated_text),
      field("max_factor", &D::max_factor, "1", in(1, inf, "[)"), "upper truncation / median (lognormal) or / d63")
          .when(truncated, truncated_text),
  }};
  return sc;
}

}  // namespace

const Schema& schema() {
  static const Schema sc = make_schema();
  return sc;
}

std::string key_unit(std::string_view dotted_key) {
  std::vector<std::string_view> path;  // the key's parts without array indices (species.0.radius -> species, radius)
  for (std::size_t start = 0; start <= dotted_key.size();) {
    const auto dot = std::min(dotted_key.find('.', start), dotted_key.size());
    const auto part = dotted_key.substr(start, dot - start);
    if (part.empty() || part.find_first_not_of("0123456789") != std::string_view::npos) path.push_back(part);
    start = dot + 1;
  }
  auto in = [&](const auto& table, std::string_view key) -> std::string {
    for (const auto& f : table.fields)
      if (f.key == key) return f.unit.empty() ? "text" : std::string(f.unit);
    return "text";
  };
  if (!path.empty() && path[0] == "stage") {  // stage.1.piston.pressure: the key of the section it changes
    path.erase(path.begin());
    if (path.size() == 1) return path[0] == "hold" || path[0] == "start" ? "s" : path[0] == "piston_speed" ? "m/s"
                                 : path[0] == "settled_energy"                ? "J"
                                                                              : "text";
  }
  const Schema& sc = schema();
  if (path.size() == 2 && path[0] == "material") return in(sc.material, path[1]);
  if (path.size() == 3 && path[0] == "material" && path[1] == "dlvo") return in(sc.dlvo, path[2]);
  if (path.size() == 2 && path[0] == "species") return in(sc.species, path[1]);
  if (path.size() == 3 && path[0] == "species" && path[1] == "distribution") return in(sc.distribution, path[2]);
  if (path.size() == 3 && path[0] == "species" && path[1] == "material") return in(sc.material, path[2]);
  if (path.size() == 2)
    for (const auto& [name, table] : sc.tables)
      if (name == path[0]) return in(table, path[1]);
  return "text";
}

}  // namespace sedem::loader_detail
