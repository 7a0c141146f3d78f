// [[stage]] tables (issue 17): each stage's scenario is the base with the stage's changes, keys resolved from others
// follow them, a ramp is a stage's own, the resolved file reads back to the same stages, and what may not change is
// refused naming the stage. (The bad-input corpus has one file per refusal: tests/bad_input/108-114.)
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "core/error.hpp"
#include "scenario/loader.hpp"

namespace sedem {
namespace {

constexpr const char* staged = R"([run]
duration = 2
[material]
friction = 0.1
adhesion = 5
[[species]]
radius = 5e-5
volume_fraction = 0.05

[[stage]]
name = "press"
start = "settled"
piston = { mode = "darcy", pressure = 1e4, ramp = 0.2 }

[[stage]]
name = "sticky"
start = 1.0
hold = 0.3
material = { friction = 0.4, dlvo = { surface_potential = -0.01 } }
gravity = { tilt = 0.1 }

[[stage]]
name = "unload"
piston = { pressure = 0 }
output = { timeseries_interval = 0.01 }
)";

std::string error_of(std::string_view text) {
  try {
    load_scenario_string(text, "staged.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no InputError thrown>";
}

TEST(Stages, EachStageIsTheScenarioSoFarWithItsChanges) {
  const Scenario s = load_scenario_string(staged, "staged.toml").scenario;
  ASSERT_EQ(s.stages.size(), 3u);
  EXPECT_EQ(s.piston_mode, "none");
  const Scenario &press = *s.stages[0].scenario, &sticky = *s.stages[1].scenario, &unload = *s.stages[2].scenario;
  EXPECT_EQ(s.stages[0].start_kind, "settled");
  EXPECT_FALSE(s.stages[0].piston_start_given);
  EXPECT_EQ(press.piston_mode, "darcy");
  EXPECT_EQ(press.piston_pressure, 1e4);
  EXPECT_EQ(press.piston_ramp, 0.2);
  EXPECT_EQ(press.piston_friction, 0.1);  // resolved from [material] friction
  EXPECT_EQ(press.material.adhesion, 5);
  // Stage 2: a time start with a hold; the DLVO table replaces the adhesion value; friction follows everywhere it
  // was not given; the ramp of stage 1 is not carried.
  EXPECT_EQ(s.stages[1].start_kind, "time");
  EXPECT_EQ(s.stages[1].start, 1.0);
  EXPECT_EQ(s.stages[1].hold, 0.3);
  EXPECT_TRUE(sticky.material.dlvo.has_value());
  EXPECT_NE(sticky.material.adhesion, 5);
  EXPECT_EQ(sticky.material.friction, 0.4);
  EXPECT_EQ(sticky.piston_friction, 0.4);
  EXPECT_EQ(sticky.bottom_friction, 0.4);
  EXPECT_EQ(sticky.species[0].material.friction, 0.4);
  EXPECT_EQ(sticky.tilt, 0.1);
  EXPECT_EQ(sticky.piston_pressure, 1e4);
  EXPECT_EQ(sticky.piston_ramp, 0);
  // Stage 3 starts when the hold before it is over and keeps what stage 2 changed.
  EXPECT_EQ(s.stages[2].start_kind, "after");
  EXPECT_EQ(unload.piston_pressure, 0);
  EXPECT_EQ(unload.tilt, 0.1);
  EXPECT_EQ(unload.material.friction, 0.4);
  EXPECT_EQ(unload.timeseries_interval, 0.01);
  EXPECT_EQ(sticky.timeseries_interval, s.timeseries_interval);
  // Nothing else moves: the box, the species, the duration.
  for (const Stage& st : s.stages) {
    EXPECT_EQ(st.scenario->width, s.width);
    EXPECT_EQ(st.scenario->species[0].volume_fraction, s.species[0].volume_fraction);
    EXPECT_EQ(st.scenario->duration, s.duration);
    EXPECT_TRUE(st.scenario->stages.empty());
  }
}

TEST(Stages, ResolvedTomlReadsBackToTheSameStages) {
  const Scenario first = load_scenario_string(staged, "staged.toml").scenario;
  const std::string resolved = to_resolved_toml(first);
  SCOPED_TRACE(resolved);
  const Scenario again = load_scenario_string(resolved, "staged.toml").scenario;
  ASSERT_EQ(again.stages.size(), first.stages.size());
  for (std::size_t k = 0; k < first.stages.size(); ++k) {
    const Stage &a = first.stages[k], &b = again.stages[k];
    EXPECT_EQ(a.name, b.name);
    EXPECT_EQ(a.start_kind, b.start_kind);
    EXPECT_EQ(a.start, b.start);
    EXPECT_EQ(a.hold, b.hold);
    EXPECT_EQ(a.piston_start_given, b.piston_start_given);
    EXPECT_EQ(to_resolved_toml(*a.scenario), to_resolved_toml(*b.scenario)) << "stage " << k + 1;
  }
  EXPECT_EQ(to_resolved_toml(again), resolved);
}

TEST(Stages, SetReachesAStageByIndex) {
  const Scenario s = load_scenario_string(staged, "staged.toml", {"stage.0.piston.pressure=3e4"}).scenario;
  EXPECT_EQ(s.stages[0].scenario->piston_pressure, 3e4);
  EXPECT_EQ(s.stages[1].scenario->piston_pressure, 3e4);  // carried on
}

TEST(Stages, WhatCannotChangeIsRefusedNamingTheStage) {
  const std::string base = "[[species]]\nradius = 5e-5\nvolume_fraction = 0.05\n";
  EXPECT_NE(error_of(base + "[[stage]]\nname = \"x\"\nstart = 0.1\nspecies = []\n")
                .find("[[stage]] 1 'x': [species] cannot change during a run"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[stage]]\nstart = 0.1\npiston = { mode = \"darcy\", pressure = -1 }\n")
                .find("staged.toml:6:39: [[stage]] 1: [piston] pressure = -1: expected a value in [0, inf) (Pa)"),
            std::string::npos)
      << error_of(base + "[[stage]]\nstart = 0.1\npiston = { mode = \"darcy\", pressure = -1 }\n");
  EXPECT_NE(error_of(base + "[[stage]]\nstart = 0.1\ntime_step = { mode = \"fixed\" }\n")
                .find("[time_step] cannot change during a run"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[stage]]\nstart = 0.1\nhold = -1\n").find("hold = -1: expected a value in [0, inf) (s)"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[stage]]\nstart = 0.1\npiston = 3\n").find("piston = 3: expected a table"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[stage]]\nstart = 0.1\nstrat = 1\n").find("strat: unknown key; did you mean 'start'?"),
            std::string::npos);
  EXPECT_NE(error_of(base + "[[stage]]\nstart = -1\n").find("expected a time in [0, inf) (s)"), std::string::npos);
  // A stage after the end is legal (a shortened run): it is warned, and never begins.
  const auto late = load_scenario_string(base + "[[stage]]\nstart = 5\n", "staged.toml");
  ASSERT_EQ(late.warnings.size(), 1u);
  EXPECT_NE(late.warnings[0].find("at or after the end of the run ([run] duration = 1 s)"), std::string::npos)
      << late.warnings[0];
}

}  // namespace
}  // namespace sedem
