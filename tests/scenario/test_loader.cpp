// Scenario loader: defaults, round trip through the resolved TOML, --set overrides, and one message check
// (file:line:column, key, range with unit) per validation rule.
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/error.hpp"
#include "physics/dlvo.hpp"
#include "scenario/loader.hpp"
#include "scenario/sedem_schema.hpp"

namespace sedem {
namespace {

namespace fs = std::filesystem;

constexpr const char* minimal = R"([[species]]
radius = 5e-5
volume_fraction = 0.1
)";

LoadResult load(std::string_view text, const std::vector<std::string>& overrides = {}) {
  return load_scenario_string(text, "demo.toml", overrides);
}

// The whole InputError text, or a marker that fails every substring check below.
std::string error_of(std::string_view text, const std::vector<std::string>& overrides = {}) {
  try {
    load(text, overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError thrown>";
}

std::string error_of_file(const std::string& path) {
  try {
    load_scenario(path);
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError thrown>";
}

struct Case {
  const char* toml;
  const char* expected;  // substring of the error text
};

void expect_errors(const std::vector<Case>& cases) {
  for (const auto& c : cases) {
    const std::string text = error_of(c.toml);
    EXPECT_NE(text.find(c.expected), std::string::npos) << "scenario:\n"
                                                        << c.toml << "\nexpected: " << c.expected << "\ngot:\n"
                                                        << text;
  }
}

void expect_same(const Material& a, const Material& b) {
  EXPECT_EQ(a.density, b.density);
  EXPECT_EQ(a.youngs_modulus, b.youngs_modulus);
  EXPECT_EQ(a.poisson_ratio, b.poisson_ratio);
  EXPECT_EQ(a.restitution_energy, b.restitution_energy);
  EXPECT_EQ(a.friction, b.friction);
  EXPECT_EQ(a.adhesion, b.adhesion);
  ASSERT_EQ(a.dlvo.has_value(), b.dlvo.has_value());
  if (!a.dlvo) return;
  EXPECT_EQ(a.dlvo->hamaker, b.dlvo->hamaker);
  EXPECT_EQ(a.dlvo->separation, b.dlvo->separation);
  EXPECT_EQ(a.dlvo->valence, b.dlvo->valence);
  EXPECT_EQ(a.dlvo->surface_potential, b.dlvo->surface_potential);
  EXPECT_EQ(a.dlvo->temperature, b.dlvo->temperature);
  EXPECT_EQ(a.dlvo->salt_concentration, b.dlvo->salt_concentration);
  EXPECT_EQ(a.dlvo->permittivity, b.dlvo->permittivity);
  EXPECT_EQ(a.dlvo->form, b.dlvo->form);
}

void expect_same(const Scenario& a, const Scenario& b) {
  EXPECT_EQ(a.source_file, b.source_file);
  EXPECT_EQ(a.duration, b.duration);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(a.output, b.output);
  EXPECT_EQ(a.width, b.width);
  EXPECT_EQ(a.height, b.height);
  EXPECT_EQ(a.lateral, b.lateral);
  EXPECT_EQ(a.side_wall_friction, b.side_wall_friction);
  EXPECT_EQ(a.fluid_density, b.fluid_density);
  EXPECT_EQ(a.viscosity, b.viscosity);
  EXPECT_EQ(a.viscosity_model, b.viscosity_model);
  EXPECT_EQ(a.fixed_concentration, b.fixed_concentration);
  EXPECT_EQ(a.concentration_cap, b.concentration_cap);
  EXPECT_EQ(a.fluid_velocity_z, b.fluid_velocity_z);
  EXPECT_EQ(a.g, b.g);
  EXPECT_EQ(a.buoyancy, b.buoyancy);
  EXPECT_EQ(a.tilt, b.tilt);
  expect_same(a.material, b.material);
  ASSERT_EQ(a.species.size(), b.species.size());
  for (std::size_t i = 0; i < a.species.size(); ++i) {
    const Species &x = a.species[i], &y = b.species[i];
    EXPECT_EQ(x.name, y.name);
    EXPECT_EQ(x.distribution.kind, y.distribution.kind);
    EXPECT_EQ(x.distribution.radius, y.distribution.radius);
    EXPECT_EQ(x.distribution.radii, y.distribution.radii);
    EXPECT_EQ(x.distribution.fractions, y.distribution.fractions);
    EXPECT_EQ(x.distribution.median, y.distribution.median);
    EXPECT_EQ(x.distribution.sigma_ln, y.distribution.sigma_ln);
    EXPECT_EQ(x.distribution.min_factor, y.distribution.min_factor);
    EXPECT_EQ(x.distribution.max_factor, y.distribution.max_factor);
    EXPECT_EQ(x.distribution.basis, y.distribution.basis);
    EXPECT_EQ(x.distribution.cumulative, y.distribution.cumulative);
    EXPECT_EQ(x.distribution.d63, y.distribution.d63);
    EXPECT_EQ(x.distribution.n, y.distribution.n);
    EXPECT_EQ(x.volume_fraction, y.volume_fraction);
    EXPECT_EQ(x.count, y.count);
    expect_same(x.material, y.material);
  }
  EXPECT_EQ(a.insertion_mode, b.insertion_mode);
  EXPECT_EQ(a.insertion_file, b.insertion_file);
  EXPECT_EQ(a.gap, b.gap);
  EXPECT_EQ(a.column_count, b.column_count);
  EXPECT_EQ(a.max_attempts, b.max_attempts);
  EXPECT_EQ(a.max_sweeps, b.max_sweeps);
  EXPECT_EQ(a.hertz, b.hertz);
  EXPECT_EQ(a.switch_band, b.switch_band);
  EXPECT_EQ(a.tangential_damping, b.tangential_damping);
  EXPECT_EQ(a.friction_model, b.friction_model);
  EXPECT_EQ(a.regularization_velocity, b.regularization_velocity);
  EXPECT_EQ(a.friction_cap, b.friction_cap);
  EXPECT_EQ(a.bottom_friction, b.bottom_friction);
  EXPECT_EQ(a.bottom_adhesion, b.bottom_adhesion);
  EXPECT_EQ(a.rigid_walls, b.rigid_walls);
  EXPECT_EQ(a.dt_mode, b.dt_mode);
  EXPECT_EQ(a.dt_value, b.dt_value);
  EXPECT_EQ(a.paper_factor, b.paper_factor);
  EXPECT_EQ(a.collision_fraction, b.collision_fraction);
  EXPECT_EQ(a.stiffness_fraction, b.stiffness_fraction);
  EXPECT_EQ(a.drag_fraction, b.drag_fraction);
  EXPECT_EQ(a.max_growth, b.max_growth);
  EXPECT_EQ(a.exact_drag, b.exact_drag);
  EXPECT_EQ(a.skin, b.skin);
  EXPECT_EQ(a.timeseries_interval, b.timeseries_interval);
  EXPECT_EQ(a.snapshot_interval, b.snapshot_interval);
  EXPECT_EQ(a.track, b.track);
  EXPECT_EQ(a.track_interval, b.track_interval);
  EXPECT_EQ(a.progress_interval, b.progress_interval);
}

// A scenario directory under the system temp dir, removed afterwards.
struct TempDir {
  fs::path path =
      fs::temp_directory_path() / ("sedem_loader_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
                                   ::testing::UnitTest::GetInstance()->current_test_info()->name());
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path / name) << text;
    return (path / name).string();
  }
};

// The unit of a --set key, for the header cells of sweep.csv: from the schema, "text" for strings and unknown keys.
TEST(Loader, KeyUnitComesFromTheSchema) {
  using loader_detail::key_unit;
  EXPECT_EQ(key_unit("material.adhesion"), "N/m");
  EXPECT_EQ(key_unit("material.poisson_ratio"), "1");
  EXPECT_EQ(key_unit("material.dlvo.hamaker"), "J");
  EXPECT_EQ(key_unit("species.0.radius"), "m");
  EXPECT_EQ(key_unit("species.1.distribution.median"), "m");
  EXPECT_EQ(key_unit("species.0.material.youngs_modulus"), "Pa");
  EXPECT_EQ(key_unit("piston.pressure"), "Pa");
  EXPECT_EQ(key_unit("run.duration"), "s");
  EXPECT_EQ(key_unit("piston.mode"), "text");
  EXPECT_EQ(key_unit("species.0.name"), "text");
  EXPECT_EQ(key_unit("no.such_key"), "text");
  EXPECT_EQ(key_unit("stage.1.piston.pressure"), "Pa");  // a stage changes the key of its section
  EXPECT_EQ(key_unit("stage.0.material.adhesion"), "N/m");
  EXPECT_EQ(key_unit("stage.0.hold"), "s");
}

TEST(Loader, MinimalScenarioGetsDefaultsAndResolvedAutos) {
  const LoadResult r = load(minimal);
  const Scenario& s = r.scenario;
  EXPECT_TRUE(r.warnings.empty());
  EXPECT_EQ(s.source_file, "demo.toml");
  EXPECT_EQ(s.output, "output/demo");
  EXPECT_EQ(s.duration, 1.0);
  EXPECT_EQ(s.width, 1e-3);
  EXPECT_EQ(s.height, 1e-2);
  EXPECT_FALSE(s.fixed_concentration.has_value());
  EXPECT_EQ(s.material.youngs_modulus, 1e11);
  ASSERT_EQ(s.species.size(), 1u);
  EXPECT_EQ(s.species[0].name, "species0");
  EXPECT_EQ(s.species[0].distribution.kind, "mono");
  EXPECT_EQ(s.species[0].distribution.radius, 5e-5);
  EXPECT_EQ(s.species[0].volume_fraction, 0.1);
  EXPECT_EQ(s.species[0].count, 0);
  EXPECT_DOUBLE_EQ(s.gap, 1e-3 * 5e-5);  // random: 1e-3 r_min
  EXPECT_DOUBLE_EQ(s.skin, 0.2 * 1e-4);  // 0.2 d_max
  EXPECT_EQ(s.bottom_friction, s.material.friction);
  EXPECT_EQ(s.bottom_adhesion, s.material.adhesion);
}

TEST(Loader, AutosFollowTheSizesAndTheMaterial) {
  const Scenario s = load(R"([material]
friction = 0.3
adhesion = 100
[[species]]
distribution = { kind = "discrete", radii = [2.5e-5, 5e-5], fractions = [0.5, 0.5] }
volume_fraction = 0.05
[[species]]
distribution = { kind = "lognormal", median = 4e-5, max_factor = 1.5 }
count = 10
)")
                         .scenario;
  EXPECT_DOUBLE_EQ(s.gap, 1e-3 * 0.5 * 4e-5);  // lognormal lower bound 0.5 x 4e-5 beats 2.5e-5
  EXPECT_DOUBLE_EQ(s.skin, 0.2 * 2 * 6e-5);    // lognormal bound 1.5 x 4e-5 beats 5e-5
  EXPECT_EQ(s.bottom_friction, 0.3);
  EXPECT_EQ(s.bottom_adhesion, 100);
  EXPECT_DOUBLE_EQ(load("[insertion]\nmode = \"column\"\n[[species]]\nradius = 5e-5\n").scenario.gap, 1e-3);
}

TEST(Loader, SpeciesMaterialIsGlobalThenOverrides) {
  const Scenario s = load(R"([material]
friction = 0.2
[material.dlvo]
salt_concentration = 0.1
[[species]]
radius = 5e-5
volume_fraction = 0.1
material = { density = 4000, adhesion = 30 }
[[species]]
radius = 2e-5
volume_fraction = 0.1
material = { dlvo = { form = "literal" } }
)")
                         .scenario;
  ASSERT_TRUE(s.material.dlvo.has_value());
  EXPECT_DOUBLE_EQ(s.material.adhesion, physics::dlvo_adhesion(*s.material.dlvo));
  EXPECT_EQ(s.species[0].material.density, 4000);
  EXPECT_EQ(s.species[0].material.friction, 0.2);
  EXPECT_EQ(s.species[0].material.adhesion, 30);
  EXPECT_FALSE(s.species[0].material.dlvo.has_value());
  ASSERT_TRUE(s.species[1].material.dlvo.has_value());
  EXPECT_EQ(s.species[1].material.dlvo->salt_concentration, 0.1);  // starts from the global DLVO parameters
  EXPECT_NEAR(s.species[1].material.adhesion, 0.0059, 0.5e-4);     // literal eq. (4), PHYSICS §5
}

constexpr const char* rich = R"([run]
duration = 0.25
seed = 42
output = "out dir/\"quoted\""
[domain]
width = 2e-3
height = 5e-3
lateral = "periodic"
side_wall_friction = 0.05
[fluid]
density = 1100
viscosity = 2e-3
viscosity_model = "constant"
concentration = 0.1
concentration_cap = 0.5
velocity_z = -1e-3
[gravity]
g = 9.8
buoyancy = false
tilt = 0.3
[material]
density = 2650
youngs_modulus = 1e7
poisson_ratio = 0.3
restitution_energy = 1
friction = 0
[material.dlvo]
hamaker = 2e-20
salt_concentration = 1e-2
form = "literal"
[[species]]
name = "coarse"
distribution = { kind = "discrete", radii = [4e-5, 5e-5], fractions = [0.25, 0.75] }
volume_fraction = 0.025
material = { friction = 0.3, adhesion = 100 }
[[species]]
distribution = { kind = "lognormal", median = 2.5e-5, sigma_ln = 0.2, min_factor = 0.6, max_factor = 1.7 }
count = 3820
[insertion]
gap = 1e-7
max_attempts = 1000
[contact]
hertz = "paper"
switch_band = 0
tangential_damping = 0.2
friction_model = "regularized"
regularization_velocity = 1e-4
friction_cap = "thornton"
[walls]
bottom_adhesion = 10
rigid = true
[time_step]
mode = "fixed"
value = 1e-8
collision_fraction = 0.01
stiffness_fraction = 1.4
drag_fraction = 1
max_growth = 0
exact_drag = true
[neighbor]
skin = 1e-5
[output]
timeseries_interval = 1e-2
snapshot_interval = 0.1
track = [0, 7, 3819]
track_interval = 1e-4
progress_interval = 10
)";

TEST(Loader, ResolvedTomlRoundTripsEveryField) {
  for (const char* text : {minimal, rich}) {
    const Scenario first = load(text).scenario;
    const std::string resolved = to_resolved_toml(first);
    const LoadResult again = load(resolved);
    SCOPED_TRACE(resolved);
    expect_same(first, again.scenario);
    EXPECT_TRUE(again.warnings.empty());
    EXPECT_EQ(to_resolved_toml(again.scenario), resolved);
  }
}

// The size-distribution keys (issue 17): diameters are written back as radii, the basis resolved.
TEST(Loader, ResolvedTomlRoundTripsTheSizeDistributions) {
  const char* text = R"([insertion]
mode = "dense"
max_sweeps = 5000
[[species]]
distribution = { kind = "table", basis = "number", diameters = [1e-5, 2e-5, 4e-5], cumulative = [0, 0.4, 1] }
volume_fraction = 0.1
[[species]]
distribution = { kind = "rosin-rammler", d63 = 4e-5, n = 3.5, min_factor = 0.2, max_factor = 3 }
volume_fraction = 0.1
[[species]]
distribution = { kind = "lognormal", basis = "volume", median_diameter = 6e-5, sigma_ln = 0.2 }
count = 100
[[species]]
diameter = 8e-5
count = 10
)";
  const Scenario first = load(text).scenario;
  EXPECT_EQ(first.species[0].distribution.radii, (std::vector<double>{5e-6, 1e-5, 2e-5}));
  EXPECT_EQ(first.species[1].distribution.basis, "volume");
  EXPECT_EQ(first.species[2].distribution.median, 3e-5);
  EXPECT_EQ(first.species[3].distribution.radius, 4e-5);
  const std::string resolved = to_resolved_toml(first);
  EXPECT_NE(resolved.find("radii = [5e-6, 1e-5, 2e-5]"), std::string::npos) << resolved;
  EXPECT_EQ(resolved.find("diameter"), std::string::npos) << resolved;
  const LoadResult again = load(resolved);
  SCOPED_TRACE(resolved);
  expect_same(first, again.scenario);
  EXPECT_TRUE(again.warnings.empty());
  EXPECT_EQ(to_resolved_toml(again.scenario), resolved);
}

// Found by the fuzzer: control characters, DEL included, must be escaped so the resolved file loads back.
TEST(Loader, ResolvedTomlEscapesControlCharactersInStrings) {
  const Scenario first = load(minimal, {"run.output=\"a\\u007fb\\u0001c\""}).scenario;
  ASSERT_EQ(first.output, std::string("a\x7f"
                                      "b\x01"
                                      "c"));
  const std::string resolved = to_resolved_toml(first);
  EXPECT_EQ(load(resolved).scenario.output, first.output) << resolved;
}

// Species names head CSV columns (profiles) unescaped: only [A-Za-z0-9_.-]+, each name once (issue 19, item 11).
TEST(Loader, SpeciesNamesAreRestrictedAndDistinct) {
  for (const char* name : {"a,b\\nc", "a\\u007fb", "", "with space", "quote\\\"d"})
    EXPECT_NE(error_of(minimal, {fmt::format("species.0.name=\"{}\"", name)})
                  .find("expected 1 to 64 letters, digits, '_', '.' or '-'"),
              std::string::npos)
        << name;
  EXPECT_EQ(load(minimal, {"species.0.name=\"glass-2.5_um\""}).scenario.species[0].name, "glass-2.5_um");
  expect_errors({{"[[species]]\nname = \"a\"\nradius = 5e-5\ncount = 1\n[[species]]\nname = \"a\"\nradius = 5e-5\ncount = "
                  "1\n",
                  "demo.toml:6:8: [species.1] name = \"a\": species 0 has the same name; expected distinct names"},
                 {"[output]\ntrack = [3, 3]\n[[species]]\nradius = 5e-5\ncount = 10\n",
                  "demo.toml:2:13: [output] track[1] = 3: already listed as track[0]; expected distinct ids"}});
}

// A TOML syntax error shows the line with a caret under the column; an array left open says so (item 13).
TEST(Loader, SyntaxErrorsShowTheLineWithACaret) {
  const std::string e = error_of("[run]\nduration = = 1\n");
  EXPECT_NE(e.find("demo.toml:2:12: "), std::string::npos) << e;
  EXPECT_NE(e.find("\n    2 | duration = = 1\n      |            ^"), std::string::npos) << e;
  const std::string open = error_of("[output]\ntrack = [0, 1\ntrack_interval = 1e-3\n");
  EXPECT_NE(open.find("unterminated array: the '[' at 2:9 has no closing ']'"), std::string::npos) << open;
  EXPECT_NE(open.find("3 | track_interval = 1e-3"), std::string::npos) << open;
  // Control bytes of the line are not echoed raw.
  const std::string binary = error_of(std::string_view("[run]\nduration = \x01\x1b[2J\n"));
  EXPECT_EQ(binary.find('\x1b'), std::string::npos) << binary;
}

// A directory or a FIFO is not "no such file" (item 13).
TEST(Loader, DirectoriesAndFifosAreNamedAsSuch) {
  const TempDir dir;
  fs::create_directories(dir.path / "scenario.toml");
  EXPECT_NE(error_of_file((dir.path / "scenario.toml").string()).find("cannot read the scenario file: is a directory"),
            std::string::npos);
  ASSERT_EQ(::mkfifo((dir.path / "fifo.csv").c_str(), 0600), 0);
  const std::string path = dir.write("f.toml", "[insertion]\nmode = \"file\"\nfile = \"fifo.csv\"\n");
  EXPECT_NE(error_of_file(path).find("f.toml:3:8: [insertion] file = \"fifo.csv\": is not a regular file (a FIFO"),
            std::string::npos)
      << error_of_file(path);
  ASSERT_EQ(::mkfifo((dir.path / "fifo.toml").c_str(), 0600), 0);
  EXPECT_NE(error_of_file((dir.path / "fifo.toml").string()).find("is not a regular file"), std::string::npos);
}

// Accepted but suspicious input is warned about (item 14).
TEST(Loader, SuspiciousValuesAreWarnedAbout) {
  const auto warnings = [](const std::string& text, const std::vector<std::string>& sets = {}) {
    const LoadResult r = load(text, sets);
    return fmt::format("{}", fmt::join(r.warnings, "\n"));
  };
  EXPECT_NE(warnings(minimal, {"output.profile_times=[0.5, 2]"})
                .find("[output] profile_times[1] = 2: after the end of the run ([run] duration = 1 s)"),
            std::string::npos)
      << warnings(minimal, {"output.profile_times=[0.5, 2]"});
  EXPECT_EQ(warnings(minimal, {"output.profile_times=[0.5, 1]"}), "");
  const std::string piston = std::string(minimal) + "[piston]\nmode = \"darcy\"\n";
  EXPECT_NE(warnings(piston + "pressure = 1e5\noutlet_pressure = 2e5\n")
                .find("demo.toml:7:19: [piston] outlet_pressure = 200000 Pa is not below pressure = 100000 Pa: the "
                      "piston is not driven down"),
            std::string::npos)
      << warnings(piston + "pressure = 1e5\noutlet_pressure = 2e5\n");
  EXPECT_NE(warnings(piston + "start_height = 0.5\n").find("[piston] start_height = 0.5: 50 x [domain] height"),
            std::string::npos);
  EXPECT_EQ(warnings(piston + "start_height = 0.05\n"), "");
  // The paper's time-step rule is accepted, with its warning at the key (issue 14).
  const std::string paper = std::string(minimal) + "[time_step]\nmode = \"paper\"\npaper_factor = 0.3\n";
  EXPECT_NE(warnings(paper).find("demo.toml:5:8: [time_step] mode = \"paper\": the seed paper's rule dt = k_t r (25 "
                                 "pi^2 drho^2/(9 K^2 v_max))^(1/5) (k_t = 0.3) ignores the stiffening"),
            std::string::npos)
      << warnings(paper);
  EXPECT_NE(warnings(paper).find("unstable by design"), std::string::npos);
  EXPECT_EQ(load(paper).scenario.paper_factor, 0.3);
  EXPECT_NE(warnings(std::string(minimal) + "[time_step]\npaper_factor = 0.3\n")
                .find("[time_step] paper_factor = 0.3: ignored unless mode = \"paper\""),
            std::string::npos);
  EXPECT_NE(error_of(std::string(minimal) + "[time_step]\nmode = \"paper\"\npaper_factor = 1\n")
                .find("[time_step] paper_factor = 1: expected a value in (0, 1) (dimensionless)"),
            std::string::npos);
  EXPECT_NE(error_of(std::string(minimal) + "[fluid]\ndensity = 2500\n[time_step]\nmode = \"paper\"\n")
                .find("demo.toml:7:8: [time_step] mode = \"paper\": the paper's rule is proportional to (rho_p - "
                      "rho_f)^(2/5) and gives dt = 0 for particles of the fluid's density (2500 kg/m^3)"),
            std::string::npos)
      << error_of(std::string(minimal) + "[fluid]\ndensity = 2500\n[time_step]\nmode = \"paper\"\n");
  EXPECT_NE(error_of(piston + "start_height = 1e300\n").find("demo.toml:6:16: [piston] start_height = 1e300: more "
                                                              "than 1000 x [domain] height"),
            std::string::npos);
  // A CSV radius that its species' radius contradicts.
  const TempDir dir;
  dir.write("p.csv", "x,y,z,radius,species\n5e-4,5e-4,1e-4,5e-5,0\n2e-4,2e-4,1e-4,6e-5,0\n2e-4,7e-4,1e-4,7e-5,0\n");
  const std::string path =
      dir.write("f.toml", "[[species]]\nradius = 5e-5\n[insertion]\nmode = \"file\"\nfile = \"p.csv\"\n");
  const LoadResult r = load_scenario(path);
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0], fmt::format("{}:3: radius = 6e-05 m contradicts [species.0] radius = 5e-5 (2 rows of "
                                       "species 0 lie outside [5e-05, 5e-05] m); the file's radii are used",
                                       (dir.path / "p.csv").string()));
}

// A lognormal so narrow that its weights underflow is effectively mono: its mean volume must stay finite, so that
// the "cannot fit" check still applies (it used to be NaN, and `sedem check` then hung placing 1e9 particles).
TEST(Loader, NarrowLognormalStillChecksTheFit) {
  const std::string e = error_of(R"([[species]]
distribution = { kind = "lognormal", median = 5e-5, sigma_ln = 1e-5 }
count = 1000000000
)");
  EXPECT_NE(e.find("cannot fit"), std::string::npos) << e;
}

// Particle counts are bounded: a tiny radius at a normal volume fraction is refused before any allocation.
TEST(Loader, TooManyParticlesAreRefused) {
  const std::string e = error_of(R"([[species]]
radius = 1e-9
volume_fraction = 0.1
)");
  EXPECT_NE(e.find("particles per species"), std::string::npos) << e;
  EXPECT_NE(error_of(R"([[species]]
radius = 1e-110
volume_fraction = 0.1
)")
                .find("particles per species"),
            std::string::npos);
}

TEST(Loader, RichScenarioValuesArrive) {
  const Scenario s = load(rich).scenario;
  EXPECT_EQ(s.output, "out dir/\"quoted\"");
  EXPECT_EQ(s.fixed_concentration, 0.1);
  EXPECT_EQ(s.species[0].name, "coarse");
  EXPECT_EQ(s.species[0].material.adhesion, 100);
  EXPECT_EQ(s.species[1].name, "species1");
  EXPECT_EQ(s.species[1].count, 3820);
  EXPECT_EQ(s.dt_mode, "fixed");
  EXPECT_EQ(s.dt_value, 1e-8);
  EXPECT_EQ(s.bottom_friction, 0);  // material friction
  EXPECT_EQ(s.bottom_adhesion, 10);
  EXPECT_EQ(s.track, (std::vector<std::int64_t>{0, 7, 3819}));
}

TEST(Loader, FileInsertionResolvesThePathAndSizesFromTheCsv) {
  const TempDir dir;
  dir.write("particles.csv", "x,y,z,radius,species\n5e-4,5e-4,1e-4,6e-5,0\n5e-4,5e-4,3e-4,4e-5,0\n");
  const std::string path = dir.write("filter.toml", "[insertion]\nmode = \"file\"\nfile = \"particles.csv\"\n");
  const LoadResult r = load_scenario(path);
  EXPECT_EQ(r.scenario.insertion_file, (dir.path / "particles.csv").lexically_normal().string());
  EXPECT_TRUE(fs::path(r.scenario.insertion_file).is_absolute());
  EXPECT_DOUBLE_EQ(r.scenario.skin, 0.2 * 1.2e-4);
  EXPECT_DOUBLE_EQ(r.scenario.gap, 1e-3 * 4e-5);
  EXPECT_EQ(r.scenario.output, "output/filter");
  expect_same(r.scenario, load_scenario_string(to_resolved_toml(r.scenario), path).scenario);
}

TEST(Loader, SetOverridesNumbersIndexedSpeciesStringsAndArrays) {
  const Scenario s =
      load(minimal, {"material.adhesion=100", "species.0.radius=2.5e-5", "run.output=\"x\"", "domain.lateral=periodic",
                     "output.track=[1, 2]", "species.1.radius=1e-5", "species.1.count=5", "fluid.concentration=domain"})
          .scenario;
  EXPECT_EQ(s.material.adhesion, 100);
  EXPECT_EQ(s.bottom_adhesion, 100);
  EXPECT_EQ(s.species[0].distribution.radius, 2.5e-5);
  EXPECT_EQ(s.output, "x");
  EXPECT_EQ(s.lateral, "periodic");  // a bare word is a string
  EXPECT_EQ(s.track, (std::vector<std::int64_t>{1, 2}));
  ASSERT_EQ(s.species.size(), 2u);  // index == size appends an entry
  EXPECT_EQ(s.species[1].count, 5);
  EXPECT_FALSE(s.fixed_concentration.has_value());
}

TEST(Loader, SetSwitchesADistributionKindAndWarnsAboutTheLeftoverKey) {
  const LoadResult r = load(R"([[species]]
distribution = { kind = "mono", radius = 5e-5 }
volume_fraction = 0.1
)",
                            {"species.0.distribution.kind=lognormal", "species.0.distribution.median=3e-5"});
  EXPECT_EQ(r.scenario.species[0].distribution.kind, "lognormal");
  EXPECT_EQ(r.scenario.species[0].distribution.median, 3e-5);
  EXPECT_EQ(r.scenario.species[0].distribution.radius, SizeDistribution{}.radius);  // reset, so not written back
  ASSERT_EQ(r.warnings.size(), 1u);
  EXPECT_EQ(r.warnings[0], "demo.toml:2:42: [species.0.distribution] radius = 5e-5: ignored unless kind = \"mono\"");
}

TEST(Loader, SetErrorsNameTheArgument) {
  EXPECT_EQ(error_of(minimal, {"material.adhesion=abc"}),
            "--set material.adhesion=abc: [material] adhesion = \"abc\": expected a number in [0, inf) (N/m)");
  EXPECT_EQ(error_of(minimal, {"material.adhesio=5"}),
            "--set material.adhesio=5: [material] adhesio: unknown key; did you mean 'adhesion'?");
  EXPECT_EQ(error_of(minimal, {"materail.adhesion=5"}),
            "--set materail.adhesion=5: [materail]: unknown table; did you mean 'material'?");
  EXPECT_EQ(error_of(minimal, {"species.3.radius=1e-5"}),
            "--set species.3.radius=1e-5: no [species] entry 3 (there are 1; index 1 appends one)");
  EXPECT_EQ(error_of(minimal, {"species.x.radius=1e-5"}),
            "--set species.x.radius=1e-5: no [species] entry x (there are 1; index 1 appends one)");
  EXPECT_EQ(error_of(std::string("[run]\nduration = 1\n") + minimal, {"run.duration.x=1"}),
            "--set run.duration.x=1: 'duration' is a value, not a table");
  EXPECT_EQ(error_of(minimal, {"material.adhesion"}), "--set material.adhesion: expected dotted.key=value");
  EXPECT_EQ(error_of(minimal, {"time_step.value=inf"}),
            "--set time_step.value=inf: [time_step] value = inf: expected a finite value in (0, inf) (s)");
}

TEST(Loader, ReportsEveryErrorInFileOrder) {
  try {
    load(R"([run]
duration = 0
[material]
youngs_modulus = -1
[domain]
width = "wide"
)");
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    ASSERT_EQ(e.messages().size(), 4u) << e.what();  // + no species for random insertion
    EXPECT_EQ(e.messages()[0], "demo.toml:2:12: [run] duration = 0: expected a value in (0, inf) (s)");
    EXPECT_EQ(e.messages()[1], "demo.toml:4:18: [material] youngs_modulus = -1: expected a value in (0, inf) (Pa)");
    EXPECT_EQ(e.messages()[2], "demo.toml:6:9: [domain] width = \"wide\": expected a number in (0, inf) (m)");
    EXPECT_EQ(e.messages()[3], "demo.toml: [insertion] mode = \"random\": needs at least one [[species]] entry");
  }
}

TEST(Loader, SyntaxErrorsAndMissingFiles) {
  EXPECT_EQ(error_of("[run]\nduration = = 1\n").rfind("demo.toml:2:12: ", 0), 0u)
      << error_of("[run]\nduration = = 1\n");
  expect_errors(
      {{"[run\n", "demo.toml:1:5: "},
       {"[run]\nduration = 1\nduration = 2\n", "demo.toml:3:12: Error while parsing key-value pair: cannot redefine"}});
  EXPECT_THROW(load_scenario("/nonexistent/scenario.toml"), InputError);
  try {
    load_scenario("/nonexistent/scenario.toml");
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/scenario.toml: cannot read the scenario file: no such file");
  }
}

TEST(Loader, UnknownKeysAndTablesSuggestTheNearest) {
  expect_errors({
      {"[material]\ndensity = 2500\nyoungs_modulu = 1e9\n",
       "demo.toml:3:1: [material] youngs_modulu: unknown key; did you mean 'youngs_modulus'?"},
      {"[domian]\nwidth = 1e-3\n", "demo.toml:1:2: [domian]: unknown table; did you mean 'domain'?"},
      {"[[species]]\nradius = 5e-5\nvolume_fration = 0.1\n",
       "demo.toml:3:1: [species.0] volume_fration: unknown key; did you mean 'volume_fraction'?"},
      {"[[species]]\nradius = 5e-5\ncount = 1\ndistribution = { kind = \"mono\", raduis = 1e-5 }\n",
       "demo.toml:4:33: [species.0.distribution] raduis: unknown key; did you mean 'radius'?"},
      {"[[species]]\nradius = 5e-5\ncount = 1\nmaterial = { frction = 0.1 }\n",
       "demo.toml:4:14: [species.0.material] frction: unknown key; did you mean 'friction'?"},
      {"[material.dlvo]\nhamakr = 1e-20\n",
       "demo.toml:2:1: [material.dlvo] hamakr: unknown key; did you mean 'hamaker'?"},
      {"[output]\nzzzzzzzzzz = 1\n", "[output] zzzzzzzzzz: unknown key; known keys: timeseries_interval, "},
  });
}

TEST(Loader, WrongTypesNameTheExpectedType) {
  expect_errors({
      {"[run]\nduration = \"long\"\n", "demo.toml:2:12: [run] duration = \"long\": expected a number in (0, inf) (s)"},
      {"[run]\nseed = 1.5\n", "demo.toml:2:8: [run] seed = 1.5: expected an integer in [0, inf) (dimensionless)"},
      {"[run]\noutput = 3\n", "demo.toml:2:10: [run] output = 3: expected a string"},
      {"[gravity]\nbuoyancy = 1\n", "demo.toml:2:12: [gravity] buoyancy = 1: expected true or false"},
      {"[output]\ntrack = 3\n", "demo.toml:2:9: [output] track = 3: expected an array of integers, each in [0, inf)"},
      {"[output]\ntrack = [1, -2]\n", "demo.toml:2:13: [output] track[1] = -2: expected an integer in [0, inf)"},
      {"material = 5\n", "demo.toml:1:12: [material] = 5: expected a table"},
      {"[species]\nradius = 5e-5\n", "demo.toml:1:1: [species]: expected [[species]] tables"},
      {"species = []\n", "demo.toml:1:11: [species]: expected [[species]] tables"},
      {"[[species]]\nradius = 5e-5\ncount = 1\ndistribution = \"mono\"\n",
       "demo.toml:4:16: [species.0] distribution = \"mono\": expected a table"},
  });
}

TEST(Loader, OutOfRangeValuesNameKeyRangeAndUnit) {
  expect_errors({
      {"[material]\npoisson_ratio = 0.7\n",
       "demo.toml:2:17: [material] poisson_ratio = 0.7: expected a value in [0, 0.5) (dimensionless)"},
      {"[material]\nrestitution_energy = 0\n",
       "demo.toml:2:22: [material] restitution_energy = 0: expected a value in (0, 1] (dimensionless)"},
      {"[material]\nadhesion = -1\n", "demo.toml:2:12: [material] adhesion = -1: expected a value in [0, inf) (N/m)"},
      {"[domain]\nwidth = -1e-3\n", "demo.toml:2:9: [domain] width = -1e-3: expected a value in (0, inf) (m)"},
      {"[domain]\nheight = 0\n", "demo.toml:2:10: [domain] height = 0: expected a value in (0, inf) (m)"},
      {"[gravity]\ntilt = 2\n", "demo.toml:2:8: [gravity] tilt = 2: expected a value in [-pi/2, pi/2] (rad)"},
      {"[fluid]\nconcentration_cap = 0.6\n",
       "demo.toml:2:21: [fluid] concentration_cap = 0.6: expected a value in (0, 0.6) (dimensionless)"},
      {"[fluid]\nconcentration = 0.7\n",
       "demo.toml:2:17: [fluid] concentration = 0.7: expected \"domain\" or a value in [0, 0.55] (dimensionless)"},
      {"[fluid]\nconcentration = \"average\"\n", "[fluid] concentration = \"average\": expected \"domain\" or a value"},
      {"[time_step]\nstiffness_fraction = 1.5\n",
       "demo.toml:2:22: [time_step] stiffness_fraction = 1.5: expected a value in (0, 1.4] (dimensionless)"},
      {"[insertion]\nmax_attempts = 0\n",
       "demo.toml:2:16: [insertion] max_attempts = 0: expected an integer in [1, inf) (dimensionless)"},
      {"[[species]]\nradius = 0\ncount = 1\n",
       "demo.toml:2:10: [species.0] radius = 0: expected a value in (0, inf) (m)"},
      {"[[species]]\nradius = 5e-5\ncount = 0\n",
       "demo.toml:3:9: [species.0] count = 0: expected an integer in [1, inf) (dimensionless)"},
      {"[[species]]\nradius = 5e-5\nvolume_fraction = 0.64\n",
       "demo.toml:3:19: [species.0] volume_fraction = 0.64: expected a value in (0, 0.64) (dimensionless)"},
      {"[[species]]\ncount = 1\ndistribution = { kind = \"lognormal\", median = 5e-5, min_factor = 1.5 }\n",
       "demo.toml:3:66: [species.0.distribution] min_factor = 1.5: expected a value in (0, 1] (dimensionless)"},
      {"[[species]]\ncount = 1\ndistribution = { kind = \"discrete\", radii = [1e-5, -1e-5], fractions = [0.5, 0.5] "
       "}\n",
       "demo.toml:3:52: [species.0.distribution] radii[1] = -1e-5: expected a value in (0, inf) (m)"},
      {"[[species]]\nradius = 5e-5\ncount = 1\nmaterial = { friction = -0.1 }\n",
       "demo.toml:4:25: [species.0.material] friction = -0.1: expected a value in [0, inf) (dimensionless)"},
      {"[material.dlvo]\ntemperature = 0\n",
       "demo.toml:2:15: [material.dlvo] temperature = 0: expected a value in (0, inf) (K)"},
  });
}

TEST(Loader, NonFiniteValuesAreRejected) {
  expect_errors({
      {"[run]\nduration = nan\n", "demo.toml:2:12: [run] duration = nan: expected a finite value in (0, inf) (s)"},
      {"[fluid]\nvelocity_z = -inf\n",
       "demo.toml:2:14: [fluid] velocity_z = -inf: expected a finite value in (-inf, inf) (m/s)"},
      {"[[species]]\nradius = inf\ncount = 1\n",
       "demo.toml:2:10: [species.0] radius = inf: expected a finite value in (0, inf) (m)"},
  });
}

TEST(Loader, BadEnumStringsListTheChoices) {
  expect_errors({
      {"[domain]\nlateral = \"period\"\n",
       "demo.toml:2:11: [domain] lateral = \"period\": expected one of \"walls\", \"periodic\""},
      {"[insertion]\nmode = \"grid\"\n",
       "demo.toml:2:8: [insertion] mode = \"grid\": expected one of \"random\", \"file\", \"column\""},
      {"[time_step]\nmode = 1\n",
       "demo.toml:2:8: [time_step] mode = 1: expected one of \"adaptive\", \"fixed\", \"paper\""},
      {"[contact]\nfriction_cap = \"coulomb\"\n",
       "demo.toml:2:16: [contact] friction_cap = \"coulomb\": expected one of \"elastic\", \"net\", \"thornton\""},
      {"[material.dlvo]\nform = \"exact\"\n",
       "demo.toml:2:8: [material.dlvo] form = \"exact\": expected one of \"consistent\", \"literal\""},
      {"[[species]]\ncount = 1\ndistribution = { kind = \"gauss\" }\n",
       "demo.toml:3:25: [species.0.distribution] kind = \"gauss\": expected one of \"mono\", \"discrete\", "
       "\"lognormal\""},
  });
}

TEST(Loader, ContradictoryOptions) {
  expect_errors({
      {"[[species]]\nradius = 5e-5\ndistribution = { kind = \"mono\", radius = 5e-5 }\ncount = 1\n",
       "demo.toml:3:16: [species.0] distribution = {...}: contradicts radius; give one of them"},
      {"[[species]]\nradius = 5e-5\nvolume_fraction = 0.1\ncount = 100\n",
       "demo.toml:4:9: [species.0] count = 100: contradicts volume_fraction; give one of them"},
      {"[material]\nadhesion = 100\n[material.dlvo]\nhamaker = 1e-20\n",
       "demo.toml:2:12: [material] adhesion = 100: contradicts dlvo; give one of them"},
      {"[[species]]\nradius = 5e-5\ncount = 1\nmaterial = { adhesion = 1, dlvo = {} }\n",
       "demo.toml:4:25: [species.0.material] adhesion = 1: contradicts dlvo; give one of them"},
  });
}

TEST(Loader, MissingKeysAndConditionalRequirements) {
  expect_errors({
      {"[time_step]\nmode = \"fixed\"\n",
       "demo.toml:1:1: [time_step] value: missing; required when mode = \"fixed\": expected a float in (0, inf) (s)"},
      {"[insertion]\nmode = \"file\"\n",
       "demo.toml:1:1: [insertion] file: missing; required when mode = \"file\": expected a string"},
      {"[[species]]\ncount = 1\ndistribution = { kind = \"discrete\", radii = [1e-5] }\n",
       "demo.toml:3:16: [species.0.distribution] fractions: missing; required when kind = \"discrete\": expected an "
       "array of floats each in [0, 1] (dimensionless)"},
      {"[[species]]\ncount = 1\ndistribution = { kind = \"lognormal\" }\n",
       "demo.toml:3:16: [species.0.distribution] median: missing; required when kind = \"lognormal\""},
      {"[[species]]\nvolume_fraction = 0.1\n",
       "demo.toml:1:1: [species.0] radius: missing; give radius, diameter or distribution (m)"},
      {"[[species]]\nradius = 5e-5\n",
       "demo.toml:1:1: [species.0] volume_fraction: missing; give volume_fraction or count"},
      {"[run]\nduration = 1\n", "demo.toml: [insertion] mode = \"random\": needs at least one [[species]] entry"},
      {"[insertion]\nmode = \"column\"\n",
       "demo.toml:2:8: [insertion] mode = \"column\": needs at least one [[species]] entry"},
  });
}

TEST(Loader, DiscreteFractions) {
  expect_errors({
      {"[[species]]\ncount = 1\ndistribution = { kind = \"discrete\", radii = [1e-5, 2e-5], fractions = [0.5, 0.4] }\n",
       "demo.toml:3:71: [species.0.distribution] fractions = [0.5, 0.4]: fractions sum to 0.9; expected a sum of 1 "
       "(within 1e-09)"},
      {"[[species]]\ncount = 1\ndistribution = { kind = \"discrete\", radii = [1e-5, 2e-5], fractions = [1] }\n",
       "demo.toml:3:71: [species.0.distribution] fractions = [1]: expected one fraction per radius (2 radii)"},
  });
  EXPECT_NO_THROW(
      load("[[species]]\ncount = 1\ndistribution = { kind = \"discrete\", radii = [1e-5, 2e-5, 3e-5], "
           "fractions = [0.1, 0.2, 0.7] }\n"));  // 0.1 + 0.2 + 0.7 != 1 in binary, within 1e-9
}

TEST(Loader, PackingAndBoxSize) {
  expect_errors({
      {"[[species]]\nradius = 5e-5\nvolume_fraction = 0.4\n[[species]]\nradius = 2e-5\nvolume_fraction = 0.3\n",
       "demo.toml:6:19: [species] volume_fraction: total solids fraction 0.7 of the box cannot fit; expected a sum "
       "below 0.64 (random close packing)"},
      {"[[species]]\nradius = 5e-5\ncount = 20000\n",  // 20000 x 5.236e-13 m^3 / 1e-8 m^3 = 1.05
       "demo.toml:3:9: [species] volume_fraction: total solids fraction 1.05 of the box cannot fit"},
      {"[domain]\nwidth = 1e-4\n[[species]]\nradius = 5e-5\ncount = 1\n",
       "demo.toml:4:10: [species.0] radius = 5e-5: particle diameter 0.0001 m does not fit in the box; expected a "
       "diameter below [domain] width = 0.0001 m"},
      {"[[species]]\ndistribution = { kind = \"lognormal\", median = 3e-4 }\ncount = 1\n",
       "demo.toml:2:16: [species.0] distribution = {...}: particle diameter 0.0012 m does not fit in the box"},
      {"[insertion]\nmode = \"column\"\n[[species]]\ndistribution = { kind = \"discrete\", radii = [1e-5], fractions = "
       "[1] }\n",
       "demo.toml:4:16: [species.0.distribution] kind = \"discrete\": [insertion] mode = \"column\" needs a mono "
       "species 0"},
  });
  const LoadResult crowded = load("[[species]]\nradius = 5e-5\nvolume_fraction = 0.4\n");
  ASSERT_EQ(crowded.warnings.size(), 1u);
  EXPECT_EQ(crowded.warnings[0],
            "demo.toml:3:19: [species] volume_fraction: total solids fraction 0.4 > 0.35; random "
            "insertion may fail to place every particle");
  EXPECT_TRUE(load("[[species]]\nradius = 5e-5\nvolume_fraction = 0.35\n").warnings.empty());
}

TEST(Loader, DlvoAdhesionIsComputedAndMustBeNonNegative) {
  const Scenario s =
      load("[material.dlvo]\nsalt_concentration = 1e-4\n[[species]]\nradius = 5e-5\ncount = 1\n").scenario;
  EXPECT_NEAR(s.material.adhesion, 0.0051, 0.5e-4);  // consistent form, PHYSICS §5
  expect_errors({{"[material.dlvo]\nhamaker = 1e-21\nsurface_potential = 0.1\nsalt_concentration = 0.1\n",
                  "demo.toml:1:1: [material.dlvo]: gives adhesion K_ad = -0.0"}});
}

TEST(Loader, MissingInsertionFileIsReportedWithTheResolvedPath) {
  const TempDir dir;
  const std::string path = dir.write("filter.toml", "[insertion]\nmode = \"file\"\nfile = \"missing.csv\"\n");
  try {
    load_scenario(path);
    FAIL() << "no InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()), fmt::format("{}:3:8: [insertion] file = \"missing.csv\": no such file ({})", path,
                                                 (dir.path / "missing.csv").string()));
  }
}

TEST(Loader, ReferenceListsEveryKeyFromTheSchema) {
  const std::string md = scenario_reference_markdown();
  EXPECT_EQ(md.rfind("| key | type | unit | default | allowed range | meaning |\n", 0), 0u);
  for (const char* row : {"| `material.poisson_ratio` | float | 1 | 0.2 | [0, 0.5) |",
                          "| `time_step.value` | float | s | none | (0, inf) |", "| `species[].distribution.radii` |",
                          "| `material.dlvo.form` | string | – | \"consistent\" | one of \"consistent\", \"literal\" |",
                          "| `neighbor.skin` | float | m | auto: 0.2 d_max |", "| `output.progress_interval` |"})
    EXPECT_NE(md.find(row), std::string::npos) << row;
}

}  // namespace
}  // namespace sedem
