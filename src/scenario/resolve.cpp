// The cross-key resolve rules: exclusive options, the insertion file, particle sizes against the box, packing and
// particle counts, the piston, then the load-time defaults (gap, skin, output, floor and piston friction).
#include "scenario/resolve.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <tuple>
#include <cmath>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/units.hpp"
#include "physics/body/drag.hpp"
#include "io/csv.hpp"
#include "scenario/sedem_schema.hpp"
#include "scenario/size_distribution.hpp"

namespace sedem::loader_detail {
namespace {

namespace fs = std::filesystem;

constexpr double max_particles = 1e8;       // per species on one machine (24 GiB at ~200 B/particle)
constexpr double insertion_warning = 0.35;  // above this random sequential insertion may stall [1]
constexpr double insertion_limit = 0.55;    // random sequential insertion cannot reach this [1]
constexpr double dense_limit = 0.6;         // the dense insertion's relaxation stalls near jamming (0.64, walls lower) [1]
constexpr double min_acceptance = 1e-3;     // lognormal: least share of draws inside the truncation [1]
constexpr double rosin_rammler_warning = 0.95;  // a truncation keeping less of the distribution is warned [1]
constexpr double absurd_piston = 1e3;       // a piston start above this times L0 is an error, above 10 L0 a warning

// A truncation that keeps almost no draw (or a rejection envelope that accepts almost none) would make the sampling
// run for ever.
void check_acceptance(const toml::table& t, const std::string& label, const SizeDistribution& d, Issues& is) {
  if (d.kind != "lognormal" && d.kind != "rosin-rammler") return;
  if (d.kind == "lognormal" && d.sigma_ln == 0) return;
  if (d.kind == "rosin-rammler") {  // the truncation cuts the distribution's tails: say how much when it is a lot
    const auto q = [&d](double x) { return -std::expm1(-std::pow(x, d.n)); };
    const double share = q(d.max_factor) - q(d.min_factor);
    if (share < rosin_rammler_warning)
      is.warn(t.get("distribution"),
              fmt::format("[{}.distribution]: the truncation [min_factor, max_factor] = [{:g}, {:g}] x d63 keeps {:.3g} "
                          "of the rosin-rammler distribution (by {}) with n = {:g}, renormalised; widen it to keep the "
                          "tails",
                          label, d.min_factor, d.max_factor, share, basis_of(d), d.n));
  }
  const double kept = draw_acceptance(d);
  if (kept >= min_acceptance) return;
  const toml::node* at = t.get("distribution");
  if (d.kind == "lognormal")
    is.error(at, fmt::format("[{}.distribution]: the truncation [min_factor, max_factor] = [{:g}, {:g}] keeps only "
                             "{:.3g} of the lognormal draws with sigma_ln = {:g}; expected a truncation keeping at "
                             "least {:g} (widen it or lower sigma_ln)",
                             label, d.min_factor, d.max_factor, kept, d.sigma_ln, min_acceptance));
  else
    is.error(at, fmt::format("[{}.distribution]: the truncation [min_factor, max_factor] = [{:g}, {:g}] with n = {:g} "
                             "by volume accepts only {:.3g} of the draws; expected a truncation accepting at least "
                             "{:g} (narrow it)",
                             label, d.min_factor, d.max_factor, d.n, kept, min_acceptance));
}

// The key a species' size was given by: "distribution", "radius" or "diameter" (empty when none).
std::string_view size_key_of(const toml::table& t) {
  for (std::string_view key : {"distribution", "radius", "diameter"})
    if (t.contains(key)) return key;
  return {};
}

// File insertion: rows whose radius lies outside what their [[species]] entry's size (when given) can produce.
void check_file_radii(const io::ParticleCsv& rows, const Scenario& s, const toml::array* list, Issues& is) {
  for (std::size_t k = 0; k < s.species.size() && list; ++k) {
    const toml::table& t = *list->get(k)->as_table();
    const std::string_view key = size_key_of(t);
    if (key.empty()) continue;
    const auto [lo, hi] = radius_bounds(s.species[k].distribution);
    std::size_t outside = 0, first = 0;
    double first_r = 0;
    for (std::size_t i = 0; i < rows.size(); ++i) {
      if (static_cast<std::size_t>(rows.species[i]) != k) continue;
      if (rows.radius[i] >= lo * (1 - 1e-9) && rows.radius[i] <= hi * (1 + 1e-9)) continue;
      if (outside++ == 0) first = rows.line[i], first_r = rows.radius[i];
    }
    if (outside > 0)
      is.warn_text(
          fmt::format("{}:{}: radius = {:g} m contradicts [species.{}] {} = {} ({} rows of species {} lie "
                      "outside [{:g}, {:g}] m); the file's radii are used",
                      s.insertion_file, first, first_r, k, key, show(*t.get(key)), outside, k, lo, hi));
  }
}

// The piston must start above the whole suspension, and within reason of it; the pressures must drive it down.
void check_piston(const toml::table& root, const Scenario& s, const io::ParticleCsv& rows, Issues& is) {
  const toml::node* at = root.at_path("piston.start_height").node();
  const std::string shown = at ? show(*at) : toml_text(s.piston_start);
  double top = s.height;  // random insertion places particles up to [domain] height
  std::string what = fmt::format("the random insertion fills up to [domain] height = {:g} m", s.height);
  if (s.insertion_mode == "column" && !s.species.empty()) {
    const double r = s.species.front().distribution.radius;
    top = static_cast<double>(s.column_count) * (2 * r + s.gap);
    what = fmt::format("the column of {} particles reaches z = {:g} m", s.column_count, top);
  } else if (s.insertion_mode == "file") {
    top = 0;
    std::size_t line = 0;  // the highest particle beyond the tolerance of a wall contact
    for (std::size_t i = 0; i < rows.size(); ++i)
      if (rows.z[i] + rows.radius[i] * (1 - s.max_overlap) > top)
        top = rows.z[i] + rows.radius[i] * (1 - s.max_overlap), line = rows.line[i];
    what = fmt::format("the particle of {}:{} reaches z = {:g} m", s.insertion_file, line, top);
  }
  if (s.piston_start < top)
    is.error(at, fmt::format("[piston] start_height = {}: below the top of the suspension ({}); expected a height of "
                             "at least {:g} m",
                             shown, what, top));
  else if (s.piston_start > absurd_piston * s.height)
    is.error(at, fmt::format("[piston] start_height = {}: more than {:g} x [domain] height = {:g} m; expected a height "
                             "in [{:g}, {:g}] m",
                             shown, absurd_piston, s.height, top, absurd_piston * s.height));
  else if (s.piston_start > 10 * s.height)
    is.warn(at, fmt::format("[piston] start_height = {}: {:.3g} x [domain] height; the piston travels long through "
                            "clear liquid before it meets the suspension",
                            shown, s.piston_start / s.height));
  if (s.outlet_pressure >= s.piston_pressure) {
    const toml::node* p = root.at_path("piston.outlet_pressure").node();
    is.warn(p ? p : root.at_path("piston.pressure").node(),
            fmt::format("[piston] outlet_pressure = {:g} Pa is not below pressure = {:g} Pa: the piston is not driven "
                        "down (negative or no filtrate)",
                        s.outlet_pressure, s.piston_pressure));
  }
}

// Species names head CSV columns and tracked ids select rows: each must be given once.
void check_duplicates(const toml::table& root, const Scenario& s, Issues& is) {
  const toml::array* list = root.at_path("species").as_array();
  for (std::size_t i = 0; i < s.species.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (s.species[i].name == s.species[j].name) {
        const toml::table* t = list ? list->get(i)->as_table() : nullptr;
        is.error(t && t->get("name") ? t->get("name") : t,
                 fmt::format("[species.{}] name = {}: species {} has the same name; expected distinct names", i,
                             toml_text(s.species[i].name), j));
        break;
      }
  const toml::array* track = root.at_path("output.track").as_array();
  for (std::size_t i = 0; i < s.track.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (s.track[i] == s.track[j]) {
        is.error(track ? track->get(i) : nullptr,
                 fmt::format("[output] track[{}] = {}: already listed as track[{}]; expected distinct ids", i,
                             s.track[i], j));
        break;
      }
}

// Output intervals against the duration: below 1e-9 of it (or 1e-15 s) an interval is a mistake, never a useful
// sampling (the runner would write at every step).
void check_output_intervals(const toml::table& root, const Scenario& s, Issues& is) {
  const double smallest = std::max(1e-15, 1e-9 * s.duration);
  const std::pair<const char*, double> intervals[] = {{"timeseries_interval", s.timeseries_interval},
                                                      {"snapshot_interval", s.snapshot_interval},
                                                      {"track_interval", s.track_interval}};
  for (const auto& [key, value] : intervals)
    if (value > 0 && value < smallest)
      is.error(
          root.at_path(std::string("output.") + key).node(),
          fmt::format("[output] {} = {:g}: expected an interval of at least {:g} s (1e-9 of [run] duration = "
                      "{:g} s, and at least 1e-15 s){}",
                      key, value, smallest, s.duration, std::string_view(key) == "snapshot_interval" ? ", or 0" : ""));
}

}  // namespace

// [feed]: one rate, a piston to follow for filtration, an entry layer inside the box, and a flux that settling can carry
// away from the layer (its concentration C_f Q / (S v_St) at most 0.3, v_St of the smallest particle).
void check_feed(const toml::table& root, Scenario& s, double r_min, double r_max, Issues& is) {
  if (!(s.feed_rate > 0 || s.feed_filtration)) return;
  const toml::node* rate = root.at_path("feed.rate").node();
  if (s.feed_layer < 0) s.feed_layer = 4 * 2 * r_max;
  if (s.feed_rate > 0 && s.feed_filtration)
    is.error(rate, "[feed] rate and filtration = true: expected one of them (filtration feeds at the piston's rate)");
  if (s.feed_filtration && s.piston_mode == "none")
    is.error(root.at_path("feed.filtration").node(),
             "[feed] filtration = true: no piston; expected [piston] mode = \"darcy\" or \"massive\" (the feed "
             "replaces its filtrate)");
  if (s.dt_mode == "paper")
    is.error(root.at_path("time_step.mode").node(),
             "[time_step] mode = \"paper\" with a [feed]: expected \"adaptive\" or \"fixed\" (the paper's rule "
             "is set by the particles present at the start)");
  const double top = s.piston_mode != "none" ? s.piston_start : s.height;
  if (s.feed_layer > top - 2 * r_max)
    is.error(root.at_path("feed.layer").node(),
             fmt::format("[feed] layer = {:g} m: the entry layer reaches below the floor (its top at {:g} m); "
                         "expected a thickness in (2 r_max, {:g}) (m)",
                         s.feed_layer, top, top - 2 * r_max));
  if (s.feed_layer < 2 * 2 * r_max)
    is.error(root.at_path("feed.layer").node(),
             fmt::format("[feed] layer = {:g} m: thinner than two diameters of the largest particle; expected at "
                         "least {:g} m",
                         s.feed_layer, 4 * r_max));
  const double density = s.species.empty() ? s.material.density : s.species[0].material.density;
  const double drho = s.buoyancy ? density - s.fluid_density : density;
  const double v_min = physics::stokes_velocity(r_min, drho, s.g, s.viscosity);
  const double area = s.width * s.width;
  if (s.feed_rate > 0 && v_min > 0) {
    const double layer_concentration = s.feed_concentration * s.feed_rate / (area * v_min);
    if (layer_concentration > 0.3)
      is.error(rate, fmt::format("[feed] rate = {:g} m^3/s: the entry layer would fill to C = C_f Q / (S v_St) = "
                                 "{:.3g} (its smallest particles settle out at v_St = {:.3g} m/s); random placement "
                                 "fits up to 0.3: expected a rate of at most {:.3g} m^3/s",
                                 s.feed_rate, layer_concentration, v_min,
                                 0.3 * area * v_min / s.feed_concentration));
  }
}

// Checks that span keys and tables, then the load-time defaults (gap, skin, output, floor friction/adhesion).
// fluid.coupling = "column" (MODEL.md §17): the slab height, and what the column does not model.
void check_column(const toml::table& root, Scenario& s, double r_max, Issues& is) {
  if (s.fluid_coupling != "column") return;
  const toml::node* coupling = root.at_path("fluid.coupling").node();
  if (s.slab_height < 0) {
    s.slab_height = 3 * 2 * r_max;
  } else if (s.slab_height < 2 * r_max) {
    is.error(root.at_path("fluid.slab_height").node(),
             fmt::format("[fluid] slab_height = {:g}: a slab thinner than a particle gives a solid fraction that jumps "
                         "as particles cross it; expected at least 2 r_max = {:g} m",
                         s.slab_height, 2 * r_max));
  }
  if (!(s.viscosity > 0))
    is.error(root.at_path("fluid.viscosity").node() ? root.at_path("fluid.viscosity").node() : coupling,
             fmt::format("[fluid] viscosity = {:g}: the column's drag correlation needs mu0 > 0 (Pa s) with coupling "
                         "= \"column\"",
                         s.viscosity));
  if (!s.buoyancy)
    is.error(root.at_path("gravity.buoyancy").node(),
             "[gravity] buoyancy = false: the column coupling takes the hydrostatic buoyancy into the weight and "
             "computes only the excess pressure; expected buoyancy = true with [fluid] coupling = \"column\"");
  if (s.rotation)
    is.error(root.at_path("contact.rotation").node(),
             "[contact] rotation = true: the column coupling has no rotational drag yet; expected rotation = false "
             "with [fluid] coupling = \"column\"");
  if (s.exact_drag)
    is.error(root.at_path("time_step.exact_drag").node(),
             "[time_step] exact_drag = true: the split Stokes decay is the paper's drag; expected exact_drag = false "
             "with [fluid] coupling = \"column\" (its drag is in the force)");
}

void check_and_resolve(const toml::table& root, Scenario& s, Issues& is) {
  const bool dense = s.insertion_mode == "dense", column = s.insertion_mode == "column";
  const bool random = s.insertion_mode == "random" || dense;  // sizes drawn, positions found by the program
  const toml::array* list = root.at_path("species").as_array();
  const toml::node* mode_at = root.at_path("insertion.mode").node();
  std::vector<double> radii;  // radii that will be inserted, bounds only
  io::ParticleCsvParse csv;   // the insertion file's rows (file mode)
  if (!random && !column) {
    const toml::node* at = root.at_path("insertion.file").node();
    std::error_code ec;
    const fs::path p =
        fs::absolute((at && from_set(at->source()) ? fs::path() : fs::path(is.source).parent_path()) / s.insertion_file,
                     ec)
            .lexically_normal();
    const std::string why = s.insertion_file.empty() ? std::string() : unreadable_file(p.string());
    if (at && s.insertion_file.empty()) {
      is.error(at, "[insertion] file = \"\": expected the path of a CSV file x,y,z,radius[,species]");
    } else if (!why.empty()) {
      is.error(at, fmt::format("[insertion] file = {}: {} ({})", show(*at), why, p.string()));
    } else if (!s.insertion_file.empty()) {
      s.insertion_file = p.string();
      // The rows that parse give the radii; malformed rows are reported (with their line numbers) when the
      // particles are built, so here only an empty file is an error.
      std::vector<std::string> names;
      for (const Species& sp : s.species) names.push_back(sp.name);
      csv = io::parse_particle_csv(p, names);
      radii = csv.particles.radius;
      if (csv.rows == 0)
        is.error(at, fmt::format("[insertion] file = {}: no particle rows x,y,z,radius[,species]", show(*at)));
      check_file_radii(csv.particles, s, list, is);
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
    const std::string_view size_key = size_key_of(t);
    if (size_key.empty()) {
      is.error(&t, fmt::format("[{}] radius: missing; give radius, diameter or distribution (m)", label));
      continue;
    }
    const double d_max = 2 * radius_bounds(sp.distribution).second;
    radii.push_back(radius_bounds(sp.distribution).first);
    radii.push_back(d_max / 2);
    if (d_max >= s.width)
      is.error(t.get(size_key), fmt::format("{} = {}: particle diameter {:g} m does not fit in the box; expected a "
                                            "diameter below [domain] width = {:g} m",
                                            subject(label, size_key), show(*t.get(size_key)), d_max, s.width));
    if (random && d_max < s.width && d_max >= s.height)
      is.error(t.get(size_key), fmt::format("{} = {}: particle diameter {:g} m does not fit in the suspension; "
                                            "expected a diameter below [domain] height = {:g} m",
                                            subject(label, size_key), show(*t.get(size_key)), d_max, s.height));
    check_acceptance(t, label, sp.distribution, is);
    if (column && sp.distribution.kind != "mono")
      is.error(t.get(size_key), fmt::format("[{}.distribution] kind = \"{}\": [insertion] mode = \"column\" needs a "
                                            "mono species 0; expected \"mono\"",
                                            label, sp.distribution.kind));
    if (!random) continue;
    if (!t.contains("volume_fraction") && !t.contains("count")) {
      is.error(&t, fmt::format("[{}] volume_fraction: missing; give volume_fraction or count", label));
      continue;
    }
    const double box = s.width * s.width * s.height, mean = mean_particle_volume(sp.distribution);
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
  else if (dense && total >= dense_limit)
    is.error(total_at, fmt::format("[species] volume_fraction: total solids fraction {:.3g} of the box is beyond "
                                   "[insertion] mode = \"dense\", whose relaxation stalls near jamming (0.64 for one "
                                   "size, less beside walls); expected a sum below {}, or a packing from mode = \"file\"",
                                   total, dense_limit));
  else if (!dense && total >= insertion_limit)
    is.error(total_at, fmt::format("[species] volume_fraction: total solids fraction {:.3g} of the box is beyond "
                                   "random sequential insertion, which jams before {} (near 0.38 for one size); "
                                   "expected a sum below {}, or [insertion] mode = \"dense\" (up to {}) or \"file\"",
                                   total, insertion_limit, insertion_limit, dense_limit));
  else if (!dense && total > insertion_warning)
    is.warn(total_at, fmt::format("[species] volume_fraction: total solids fraction {:.3g} > {}; random insertion "
                                  "may fail to place every particle",
                                  total, insertion_warning));

  const double r_min = radii.empty() ? SizeDistribution{}.radius : *std::min_element(radii.begin(), radii.end());
  const double r_max = radii.empty() ? SizeDistribution{}.radius : *std::max_element(radii.begin(), radii.end());
  check_output_intervals(root, s, is);
  if (!root.at_path("run.output")) s.output = (fs::path("output") / fs::path(is.source).stem()).string();
  if (s.output.empty()) is.error(root.at_path("run.output").node(), "[run] output = \"\": expected a directory name");
  if (s.gap < 0) s.gap = column ? 1e-3 : 1e-3 * r_min;
  if (s.skin < 0) s.skin = 0.2 * 2 * r_max;
  if (!s.rotation) {  // rolling and twisting resistance act on spins: without rotation there are none
    std::vector<std::tuple<std::string, std::string, const Material*>> materials{{"material", "material", &s.material}};
    for (std::size_t i = 0; i < s.species.size(); ++i)
      materials.emplace_back(fmt::format("species.{}.material", i), fmt::format("species[{}].material", i),
                             &s.species[i].material);
    for (const auto& [table, path, m] : materials)
      for (const auto& [key, value] : {std::pair{"rolling_friction", m->rolling_friction},
                                       std::pair{"twisting_friction", m->twisting_friction}}) {
        const toml::node* at = root.at_path(path + "." + key).node();
        if (value > 0 && at)
          is.error(at, fmt::format("[{}] {} = {:g}: needs [contact] rotation = true (the translation-only model has no "
                                   "torques); expected 0 or rotation on",
                                   table, key, value));
      }
  }
  check_column(root, s, r_max, is);
  if (s.bottom_friction < 0) s.bottom_friction = s.material.friction;
  if (s.bottom_adhesion < 0) s.bottom_adhesion = s.material.adhesion;
  if (s.piston_mode != "none") {
    if (s.piston_start < 0) s.piston_start = s.height;
    if (s.piston_friction < 0) s.piston_friction = s.material.friction;
    const toml::table* pt = root.get_as<toml::table>("piston");
    const toml::node* thickness = pt ? pt->get("filter_thickness") : nullptr;
    const toml::node* permeability = pt ? pt->get("filter_permeability") : nullptr;
    if (thickness && pt->contains("filter_resistance"))
      contradiction(is, *pt, "piston", "filter_resistance", "filter_thickness");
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
    else
      check_piston(root, s, csv.particles, is);
  }
  check_feed(root, s, r_min, r_max, is);
  check_duplicates(root, s, is);
  for (std::size_t k = 0; s.dt_mode == "paper" && k < std::max<std::size_t>(1, s.species.size()); ++k) {
    const double density = s.species.empty() ? s.material.density : s.species[k].material.density;
    if (density == s.fluid_density)
      is.error(root.at_path("time_step.mode").node(),
               fmt::format("[time_step] mode = \"paper\": the paper's rule is proportional to (rho_p - rho_f)^(2/5) "
                           "and gives dt = 0 for particles of the fluid's density ({:g} kg/m^3); expected \"adaptive\" "
                           "or \"fixed\"",
                           density));
  }
  if (s.dt_mode == "paper")
    is.warn(
        root.at_path("time_step.mode").node(),
        fmt::format("[time_step] mode = \"paper\": the seed paper's rule dt = k_t r (25 pi^2 drho^2/(9 K^2 "
                    "v_max))^(1/5) (k_t = {:g}) ignores the stiffening of loaded and adhesive contacts and grows as "
                    "the bed comes to rest, past the stability bound: unstable by design (a research option, "
                    "PHYSICS §9, §15 E17)",
                    s.paper_factor));
  for (std::size_t k = 0; k < s.profile_times.size(); ++k)
    if (k > 0 && s.profile_times[k] <= s.profile_times[k - 1])
      is.error(root.at_path("output.profile_times").node(),
               fmt::format("[output] profile_times: expected increasing times; entry {} ({:g} s) follows {:g} s", k,
                           s.profile_times[k], s.profile_times[k - 1]));
    else if (s.profile_times[k] > s.duration)
      is.warn(root.at_path(fmt::format("output.profile_times[{}]", k)).node(),
              fmt::format("[output] profile_times[{}] = {:g}: after the end of the run ([run] duration = {:g} s); no "
                          "profile is written for it",
                          k, s.profile_times[k], s.duration));
}

}  // namespace sedem::loader_detail
