// The staged protocol as it runs: the next stage's time or condition, and its start on the System (the changeable
// parameters of its scenario, a piston it starts placed on the top of the packing, a pressure ramp from the present
// pressure); the plan in words for `sedem check`.
#include "app/stages.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <vector>

#include <fmt/format.h>

#include "analysis/diagnostics.hpp"
#include "scenario/build_system.hpp"
#include "scenario/loader.hpp"
#include "scenario/schema_engine.hpp"

namespace sedem::app {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string stage_name(const Scenario& s, std::int64_t k) {
  if (k == 0) return "0 (the scenario)";
  const Stage& st = s.stages[static_cast<std::size_t>(k - 1)];
  return st.name.empty() ? fmt::format("{}", k) : fmt::format("{} '{}'", k, st.name);
}

// The hold of stage k (the base scenario has none) [s].
double hold_of(const Scenario& s, std::int64_t k) { return k == 0 ? 0.0 : s.stages[static_cast<std::size_t>(k - 1)].hold; }

// The default "settled" threshold: 1/2 m_mean (0.01 v_t)^2, a mean speed of 1 % of the largest particle's Stokes
// velocity [J per particle].
double default_settled_energy(const System& sys) {
  const Particles& p = sys.particles();
  double mass = 0;
  for (std::size_t i = 0; i < p.size(); ++i) mass += p.mass[i];
  const double v = 0.01 * sys.reference_settling_velocity();
  return p.size() > 0 ? 0.5 * mass / static_cast<double>(p.size()) * v * v : 0.0;
}

// The lines of `now`'s resolved scenario that differ from `before`'s, each with its [section].
std::vector<std::string> changed_lines(const Scenario& before, const Scenario& now) {
  const auto lines = [](const Scenario& s) {
    std::vector<std::string> out;
    std::istringstream in(to_resolved_toml(s));
    std::string section;
    for (std::string line; std::getline(in, line);) {
      if (line.starts_with("[")) {
        section = line.substr(1, line.find(']') - 1);
      } else if (!line.empty() && !line.starts_with("#")) {  // "key = value  # [unit]" -> "section.key = value unit"
        std::string unit;
        if (const auto hash = line.find("  # ["); hash != std::string::npos) {
          unit = " " + line.substr(hash + 5, line.find(']', hash) - hash - 5);
          line.resize(hash);
        }
        out.push_back(section + "." + line + unit);
      }
    }
    return out;
  };
  const std::vector<std::string> a = lines(before), b = lines(now);
  std::vector<std::string> changed;
  for (const std::string& line : b)
    if (std::find(a.begin(), a.end(), line) == a.end()) changed.push_back(line);
  return changed;
}

}  // namespace

StagePlan::StagePlan(const Scenario& base, const io::RunProgress& at) : base_(&base), at_(at) {}

const Scenario& StagePlan::current() const {
  return at_.stage == 0 ? *base_ : *base_->stages[static_cast<std::size_t>(at_.stage - 1)].scenario;
}

void StagePlan::save(io::RunProgress& p) const {
  p.stage = at_.stage;
  p.stage_begun = at_.stage_begun;
  p.stage_pending = at_.stage_pending;
  p.stage_armed = at_.stage_armed;
  p.stage_piston_start = at_.stage_piston_start;
  p.stage_ramp_from = at_.stage_ramp_from;
}

double StagePlan::next_time() const {
  if (at_.stage >= count() || at_.stage_pending) return kInf;
  const Stage& next = base_->stages[static_cast<std::size_t>(at_.stage)];
  const double earliest = at_.stage_begun + hold_of(*base_, at_.stage);
  if (next.start_kind == "time") return std::max(next.start, earliest);
  if (next.start_kind == "after") return earliest;
  return kInf;
}

bool StagePlan::test_condition(const System& full, const ContactSummary& c) {
  if (at_.stage >= count() || at_.stage_pending) return false;
  const Stage& next = base_->stages[static_cast<std::size_t>(at_.stage)];
  if (next.start_kind == "time" || next.start_kind == "after") return false;
  if (full.time() < at_.stage_begun + hold_of(*base_, at_.stage)) return false;
  const std::size_t n = std::max<std::size_t>(1, full.particles().size());
  if (next.start_kind == "settled") {  // landed and at rest
    const double per_particle = full.kinetic_energy() / static_cast<double>(n);
    const double threshold = next.settled_energy > 0 ? next.settled_energy : default_settled_energy(full);
    if (!(per_particle < threshold) || analysis::floor_supported_fraction(full.particles(), c.pairs) < 1)
      return false;
    condition_note_ = fmt::format("settled: every particle on the floor, kinetic energy {:.3g} J per particle < "
                                  "{:.3g} J",
                                  per_particle, threshold);
  } else if (next.start_kind == "landed") {
    if (analysis::floor_supported_fraction(full.particles(), c.pairs) < 1) return false;
    condition_note_ = "landed: every particle rests on the floor through its contacts";
  } else {  // "piston-slow"
    // Armed once the piston was faster than the threshold in this stage (a piston placed at rest is not "slow").
    const double speed = std::abs(full.piston().velocity);
    if (!full.has_piston()) return false;
    if (!(speed < next.piston_speed)) at_.stage_armed = true;
    if (!at_.stage_armed || !(speed < next.piston_speed)) return false;
    condition_note_ = fmt::format("piston speed {:.3g} m/s < {:.3g} m/s", speed, next.piston_speed);
  }
  at_.stage_pending = true;
  return true;
}

SystemConfig StagePlan::config_of(std::int64_t k) const {
  const Scenario& s = k == 0 ? *base_ : *base_->stages[static_cast<std::size_t>(k - 1)].scenario;
  SystemConfig c = system_config(s);
  if (k > 0 && c.piston.mode != walls::PistonMode::kNone) {
    c.piston.start = at_.stage_piston_start;
    c.piston.ramp_from = at_.stage_ramp_from;
    c.piston.ramp_start = at_.stage_begun;
  }
  return c;
}

std::string StagePlan::begin_next(System& live, System* view) {
  const std::int64_t k = at_.stage + 1;
  const Stage& stage = base_->stages[static_cast<std::size_t>(k - 1)];
  const Scenario& next = *stage.scenario;
  const bool had_piston = live.has_piston();
  double start = 0;
  if (next.piston_mode != "none")  // where the piston is, was given, or the top of the packing
    start = had_piston ? live.piston_start() : stage.piston_start_given ? next.piston_start : live.packing_top();
  at_.stage_ramp_from = live.piston_pressure();
  at_.stage = k;
  at_.stage_begun = live.time();
  at_.stage_pending = false;
  at_.stage_armed = false;
  at_.stage_piston_start = start;
  const SystemConfig c = config_of(k);
  live.reconfigure(c);
  if (view && view != &live) view->reconfigure(c);
  const std::string why = stage.start_kind == "time"    ? fmt::format("at its start time")
                          : stage.start_kind == "after" ? std::string("after the hold before it")
                                                        : condition_note_;
  std::string piston;
  if (next.piston_mode != "none")
    piston = fmt::format("; piston {} at z = {:.4g} mm, P = {:g} Pa{}", had_piston ? "continues" : "starts",
                         1e3 * live.piston().position, next.piston_pressure,
                         next.piston_ramp > 0 ? fmt::format(" reached over {:g} s", next.piston_ramp) : "");
  else if (had_piston)
    piston = "; piston lifted off";
  return fmt::format("stage {} of {} begins at t = {:.6g} s ({}){}", stage_name(*base_, k), count(), live.time(), why,
                     piston);
}

void StagePlan::resume_on(System& sys) const {
  if (at_.stage > 0) sys.reconfigure(config_of(at_.stage));
}

std::string stage_plan_text(const Scenario& s) {
  if (s.stages.empty()) return {};
  std::string out = fmt::format("stages: {} after the scenario's own (stage 0, from t = 0)\n", s.stages.size());
  const Scenario* before = &s;
  for (std::size_t k = 0; k < s.stages.size(); ++k) {
    const Stage& st = s.stages[k];
    const double hold = hold_of(s, static_cast<std::int64_t>(k));
    const std::string after = hold > 0 ? fmt::format(", at least {:g} s after the stage before began", hold) : "";
    std::string when;
    if (st.start_kind == "time")
      when = fmt::format("at t = {:g} s{}", st.start, after);
    else if (st.start_kind == "after")
      when = fmt::format("{:g} s after the stage before began", hold);
    else if (st.start_kind == "settled")
      when = st.settled_energy > 0
                 ? fmt::format("when settled (every particle on the floor, kinetic energy below {:g} J per "
                               "particle){}",
                               st.settled_energy, after)
                 : fmt::format("when settled (every particle on the floor, mean speed below 1 % of v_t){}", after);
    else if (st.start_kind == "landed")
      when = "when every particle rests on the floor" + after;
    else
      when = fmt::format("when the piston, once faster, is slower than {:g} m/s{}", st.piston_speed, after);
    std::vector<std::string> changes = changed_lines(*before, *st.scenario);
    if (!st.piston_start_given)
      for (std::string& line : changes)
        if (line.starts_with("piston.start_height")) line = "the piston starts on the top of the packing";
    const std::string ramp = fmt::format("piston.ramp = {} s", loader_detail::toml_text(st.scenario->piston_ramp));
    if (st.scenario->piston_ramp > 0 && std::find(changes.begin(), changes.end(), ramp) == changes.end())
      changes.push_back(ramp);  // a stage's own, even when the stage before had the same
    out += fmt::format("  stage {}: {}; changes {}\n", stage_name(s, static_cast<std::int64_t>(k + 1)), when,
                       changes.empty() ? std::string("nothing") : fmt::format("{}", fmt::join(changes, ", ")));
    before = st.scenario.get();
  }
  return out;
}

}  // namespace sedem::app
