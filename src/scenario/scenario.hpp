// The validated, fully resolved description of one simulation (every default filled in).
// Built from TOML by scenario/loader.cpp; read by the engine and the writers. SI units throughout.
#pragma once
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "physics/dlvo.hpp"

namespace sedem {

using physics::DlvoParams;  // [material.dlvo]; defined with the DLVO formulas, below the scenario

struct Material {
  double density = 2500;            // rho_p [kg/m^3]
  double youngs_modulus = 1e11;     // E [Pa]
  double poisson_ratio = 0.2;       // nu [1]
  double restitution_energy = 0.9;  // B [1], energy ratio per collision
  double friction = 0.1;            // k_fr [1]
  double adhesion = 0;              // K_ad [N/m]
  double rolling_friction = 0;      // mu_r [1] (contact.rotation)
  double twisting_friction = 0;     // mu_tw [1] (contact.rotation)
  std::optional<DlvoParams> dlvo;   // if set, adhesion was computed from it
};

// Size distribution of one species. Radii throughout; the diameter keys of the input are halved when read.
struct SizeDistribution {
  std::string kind = "mono";      // "mono" | "discrete" | "lognormal" | "table" | "rosin-rammler"
  std::string basis;              // "volume" | "number"; empty = the kind's default (lognormal number, else volume)
  double radius = 5e-5;           // mono [m]
  std::vector<double> radii;      // discrete: the radii; table: the radii of the cumulative [m]
  std::vector<double> fractions;  // discrete: fraction of each radius by basis (sum 1)
  std::vector<double> cumulative; // table: cumulative fraction by basis (Q3 or Q0) below each radius, 0 ... 1
  double median = 5e-5;           // lognormal median radius by basis [m]
  double sigma_ln = 0.3;          // lognormal sigma of ln r [1]
  double d63 = 1e-4;              // rosin-rammler: diameter d63.2 with Q(d63) = 1 - 1/e [m]
  double n = 2;                   // rosin-rammler: uniformity exponent, Q(d) = 1 - exp(-(d/d63)^n) [1]
  double min_factor = 0.5;        // lognormal, rosin-rammler: truncation, lower bound / (median or d63) [1]
  double max_factor = 2.0;        // lognormal, rosin-rammler: truncation, upper bound / (median or d63) [1]
};

struct Species {
  std::string name;
  SizeDistribution distribution;
  double volume_fraction = 0;  // of the box W^2 * L0; used when count == 0
  std::int64_t count = 0;      // number of particles; 0 = derive from volume_fraction
  Material material;           // resolved: global [material] with per-species overrides
};

struct Scenario;

// One [[stage]] of a staged protocol: when it begins and the scenario it runs (the base scenario with the stages up
// to this one applied, each key checked as in the base). Only the keys of kStageKeys may change (loader.cpp).
struct Stage {
  std::string name;
  // What starts it: "time" (start [s]), "after" (the previous stage's hold is over), "settled" (kinetic energy per
  // particle below settled_energy), "landed" (every particle rests on the floor through contacts) or "piston-slow"
  // (|v_p|, once above it in this stage, below piston_speed). A condition is tested at each time-series row once the
  // previous hold is over; "settled" also needs every particle on the floor.
  std::string start_kind = "time";
  double start = 0;            // "time": the start [s]
  double hold = 0;             // the stage lasts at least this long before the next may begin [s]
  double settled_energy = -1;  // "settled": threshold [J per particle]; < 0: 1/2 m_mean (0.01 v_t)^2
  double piston_speed = 0;     // "piston-slow": threshold [m/s]
  bool piston_start_given = false;  // piston.start_height given by the stage (else a piston it starts sits on the top)
  std::shared_ptr<const Scenario> scenario;  // the scenario from this stage on
};

struct Scenario {
  std::string source_file;  // path of the TOML file (for messages)
  // "file:line:column" (or "--set key=value") of each value given, by dotted key ("output.track",
  // "species.0.radius"), for the messages of checks after loading; not part of the simulation.
  std::map<std::string, std::string> where;

  // [run]
  double duration = 1.0;  // [s]
  std::uint64_t seed = 1;
  std::string output = "output";  // output directory

  // [domain]
  double width = 1e-3;            // W [m], box is [0,W]^2 x [0, inf)
  double height = 1e-2;           // L0 [m], initial suspension height
  std::string lateral = "walls";  // "walls" | "periodic"
  double side_wall_friction = 0;  // [1]; 0 = frictionless side walls (eq. 9)

  // [fluid]
  double fluid_density = 1000;                        // [kg/m^3]
  double viscosity = 1e-3;                            // mu0 [Pa s]
  std::string viscosity_model = "krieger-dougherty";  // | "constant"
  std::optional<double> fixed_concentration;          // C_KD; empty = "domain" average
  double concentration_cap = 0.55;                    // [1]
  double fluid_velocity_z = 0;                        // v_l [m/s] (0 in sedimentation); column: net flux J
  std::string fluid_coupling = "paper";               // | "column" (MODEL.md §17)
  double slab_height = -1;                            // column: slab height h [m]; resolved to 3 d_max if < 0
  std::string drag_correlation = "beetstra";          // column: | "di-felice"

  // [gravity]
  double g = 9.81;  // [m/s^2]
  bool buoyancy = true;
  double tilt = 0;  // rotation of gravity about the y axis [rad] (incline tests)

  // [material] and [[species]]
  Material material;
  std::vector<Species> species;

  // [insertion]
  std::string insertion_mode = "random";  // "random" | "file" | "column" | "dense"
  std::string insertion_file;             // CSV x,y,z,radius[,species]
  double gap = -1;                        // random: g_min [m]; column: g0 [m]; resolved (> 0) after load
  std::int64_t column_count = 10;         // column: number of particles
  std::int64_t max_attempts = 100000000;  // random: total rejection attempts
  std::int64_t max_sweeps = 100000;       // dense: relaxation sweeps before giving up

  // [contact]
  std::string hertz = "standard";         // | "paper" (k_H x sqrt 2)
  double switch_band = 1e-4;              // v_h / v_t [1]; 0 = literal switch (no chatter guard either)
  double chatter_guard = 0.0;             // dead band >= guard (1-B) f_el dt/m* [1]; 0 = off (PHYSICS §4)
  double tangential_damping = 0.1;        // zeta_t [1]
  std::string friction_model = "spring";  // | "regularized" (research option, PHYSICS §6)
  double regularization_velocity = 1e-3;  // v_eps [m/s] for "regularized"
  std::string friction_cap = "elastic";   // F_max = k_fr f_el | "net" (k_fr max(f_el - F_ad, 0)) | "thornton"
  bool rotation = false;                  // rotating spheres, rolling and twisting resistance (MODEL.md §16)
  std::string rolling_model = "epsd";     // | "cdt" (constant directional torque)
  double rolling_damping = 0.3;           // eta_r [1] of the rolling and twisting dashpots (epsd)

  // [walls]
  double bottom_friction = -1;  // [1]; resolved from material.friction if < 0
  double bottom_adhesion = -1;  // [N/m]; resolved from material.adhesion if < 0
  bool rigid_walls = false;     // E*_wall = E/(1-nu^2) instead of same-material

  // [time_step]
  std::string dt_mode = "adaptive";  // | "fixed" | "paper" (the seed paper's rule, unstable by design)
  double dt_value = 0;               // fixed dt [s]
  double paper_factor = 0.1;         // k_t of the paper's rule [1]
  double collision_fraction = 0.02;  // k_c [1]
  double stiffness_fraction = 0.2;   // c_s [1]
  double drag_fraction = 0.05;       // [1]
  double max_growth = 0.02;          // dt may rise by this fraction per step [1]
  bool exact_drag = false;           // split exact drag v <- v_l + (v-v_l) exp(-dt/tau)

  // [neighbor]
  double skin = -1;  // Verlet skin [m]; resolved to 0.2 * d_max if < 0

  // [output]
  double timeseries_interval = 1e-3;   // [s]
  double snapshot_interval = 0;        // [s]; 0 = only initial and final
  std::vector<std::int64_t> track;     // particle ids
  double track_interval = 1e-3;        // [s]
  double progress_interval = 2.0;      // wall seconds between progress lines
  double checkpoint_interval = 600.0;  // wall seconds between checkpoints
  double max_overlap = 0.05;           // fault when an overlap exceeds this fraction of the smaller radius
  std::vector<double> profile_times;   // [s] times of profiles/profile_<t>.csv (one is also written at the end)
  std::int64_t profile_bins = 50;      // slabs of a profile over the height of the packing
  bool contact_network = true;         // at each snapshot: contacts_<k>.vtp, walls_<k>.vtp, contacts.pvd, stress
  bool h5part = false;                 // the snapshot series also as one H5Part file, snapshots.h5part

  // [piston] (PHYSICS.md §8): a plane at z_p with normal -z, driven by P_press through the cake and the filter
  std::string piston_mode = "none";   // "none" | "darcy" (massless, quasi-static) | "massive"
  double piston_pressure = 1e6;       // P_press [Pa]
  double outlet_pressure = 0;         // P0 [Pa]
  double piston_start = -1;           // z_p(0) [m]; resolved to L0 if < 0
  double filter_resistance = 4.4e11;  // R_m = h_f / k_f [1/m] (inferred for the paper case, §8)
  double filter_thickness = 0;        // h_f [m]; with filter_permeability replaces filter_resistance
  double filter_permeability = 0;     // k_f [m^2]
  double piston_friction = -1;        // [1]; resolved from material.friction if < 0
  double piston_mass = 0;             // M_p [kg] ("massive")
  std::int64_t cake_interval = 50;    // steps between updates of the cake height and porosity in R_tot
  double piston_ramp = 0;             // [s]: P_press rises linearly over this time (from 0, or the last stage's)

  // [feed]: suspension entering through the top (app/feed.cpp): the scenario's species by their volume shares, placed
  // without overlap in an entry layer below the piston (or below L0), at a volume rate or at the piston's filtrate rate.
  double feed_rate = 0;             // Q: suspension volume per time [m^3/s]; 0 = no feed (unless filtration)
  double feed_concentration = 0.1;  // C_f: solids fraction of the fed suspension [1]
  bool feed_filtration = false;     // Q = S |v_p|: the suspension replaces the filtrate the piston presses out
  double feed_layer = -1;           // thickness of the entry layer [m]; resolved to 4 d_max if < 0

  // [[stage]]: the protocol after the base scenario (stage 0), in order.
  std::vector<Stage> stages;
};

// Where the value of `key` was given ("file:line:column"), or the scenario file when it was not.
inline std::string location(const Scenario& s, const std::string& key) {
  const auto it = s.where.find(key);
  return it != s.where.end() ? it->second : s.source_file;
}

}  // namespace sedem
