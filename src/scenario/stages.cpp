// The [[stage]] tables of a staged protocol: each stage's own keys (name, start, hold, thresholds) and the sections
// it changes, limited to the keys that may change during a run; each stage's scenario is read by the same schema.
#include "scenario/stages.hpp"

#include "scenario/sedem_schema.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace sedem::loader_detail {
namespace {

// What a stage may change, by section. A key of another section, or another key of these, cannot change once the
// particles exist (the box, the species, the insertion, the law, the time step): an input error naming the stage.
struct Changeable {
  std::string_view section;
  std::vector<std::string_view> keys;
};
const std::array<Changeable, 6>& changeable() {
  static const std::array<Changeable, 6> list{{
      {"piston",
       {"mode", "pressure", "outlet_pressure", "ramp", "start_height", "filter_resistance", "filter_thickness",
        "filter_permeability", "friction", "mass", "cake_interval"}},
      {"material", {"adhesion", "friction", "dlvo"}},
      {"walls", {"bottom_friction", "bottom_adhesion"}},
      {"gravity", {"g", "tilt"}},
      {"fluid", {"velocity_z"}},
      {"output",
       {"timeseries_interval", "snapshot_interval", "track_interval", "progress_interval", "checkpoint_interval"}},
  }};
  return list;
}

constexpr std::array<std::string_view, 5> kStageKeys{"name", "start", "hold", "settled_energy", "piston_speed"};
constexpr std::array<std::string_view, 3> kConditions{"settled", "landed", "piston-slow"};

std::string stage_label(std::size_t k, const std::string& name) {
  return name.empty() ? fmt::format("[[stage]] {}", k + 1) : fmt::format("[[stage]] {} '{}'", k + 1, name);
}

// A stage's own scalar key into out (a float in range); false when absent or refused.
bool stage_number(const toml::table& t, std::string_view key, const std::string& label, const Range& range,
                  std::string_view unit, double& out, Issues& is) {
  const toml::node* n = t.get(key);
  if (!n) return false;
  if (const std::string why = read_scalar(*n, out, range, unit); !why.empty()) {
    is.error(n, fmt::format("{}: {} = {}: {}", label, key, show(*n), why));
    return false;
  }
  return true;
}

// The stage's sections into merged (the scenario so far): each key checked against changeable(); an adhesion given
// by value replaces a DLVO table and the reverse.
void merge_sections(toml::table& t, const std::string& label, toml::table& merged, Issues& is) {
  std::vector<std::string_view> sections;
  for (const Changeable& c : changeable()) sections.push_back(c.section);
  for (auto&& [key, node] : t) {
    const std::string_view k = key.str();
    if (std::find(kStageKeys.begin(), kStageKeys.end(), k) != kStageKeys.end()) continue;
    const auto c = std::find_if(changeable().begin(), changeable().end(),
                                [&](const Changeable& x) { return x.section == k; });
    if (c == changeable().end()) {
      std::vector<std::string_view> known(kStageKeys.begin(), kStageKeys.end());
      known.insert(known.end(), sections.begin(), sections.end());
      const bool scenario_table = k == "run" || k == "domain" || k == "species" || k == "insertion" ||
                                  k == "contact" || k == "time_step" || k == "neighbor";
      is.error(key.source(), scenario_table
                                 ? fmt::format("{}: [{}] cannot change during a run (the box, the species, the "
                                               "insertion, the contact law and the time step are fixed once the "
                                               "particles exist); a stage may change [{}]",
                                               label, k, fmt::join(sections, "], ["))
                                 : fmt::format("{}: {}: unknown key; {}", label, k, suggest(k, known)));
      continue;
    }
    toml::table* section = node.as_table();
    if (!section) {
      is.error(&node, fmt::format("{}: {} = {}: expected a table ({} = {{ key = value, ... }})", label, k,
                                  show(node), k));
      continue;
    }
    toml::table* target = merged.get_as<toml::table>(k);
    if (!target) {
      merged.insert(key, toml::table{});
      target = merged.get_as<toml::table>(k);
    }
    for (auto&& [sub, value] : *section) {
      const std::string_view s = sub.str();
      if (std::find(c->keys.begin(), c->keys.end(), s) == c->keys.end()) {
        is.error(sub.source(), fmt::format("{}: [{}] {} cannot change during a run; a stage may change [{}] {}", label,
                                           k, s, k, fmt::join(c->keys, ", ")));
        continue;
      }
      if (k == "material" && s == "adhesion") target->erase("dlvo");
      if (k == "material" && s == "dlvo") target->erase("adhesion");
      // Moved, not copied: a node keeps its source region (file:line of messages) only when moved.
      value.visit([&](auto&& v) { target->insert_or_assign(sub, std::move(v)); });
    }
  }
}

// The stage's start: a time [s] or a condition; none after a stage with a hold.
void read_start(const toml::table& t, const std::string& label, std::size_t k, const std::vector<Stage>& before,
                double duration, Stage& st, Issues& is) {
  const toml::node* n = t.get("start");
  const std::string expected =
      fmt::format("expected a time in [0, inf) (s) or one of \"{}\"", fmt::join(kConditions, "\", \""));
  if (!n) {
    if (k == 0 || !(before.back().hold > 0))
      is.error(&t, fmt::format("{}: start: missing; {} (start may be left out only after a stage with a hold)", label,
                               expected));
    st.start_kind = "after";
    return;
  }
  if (const auto* text = n->as_string()) {
    const std::string v = text->get();
    if (std::find(kConditions.begin(), kConditions.end(), v) == kConditions.end())
      is.error(n, fmt::format("{}: start = {}: {}", label, show(*n), expected));
    st.start_kind = v;
    return;
  }
  st.start_kind = "time";
  if (const std::string why = read_scalar(*n, st.start, non_negative, "s"); !why.empty())
    return is.error(n, fmt::format("{}: start = {}: {}", label, show(*n), expected));
  if (st.start >= duration)
    is.warn(n, fmt::format("{}: start = {}: at or after the end of the run ([run] duration = {:g} s); this stage "
                           "and the ones after it never begin",
                           label, show(*n), duration));
  for (std::size_t j = before.size(); j-- > 0;)
    if (before[j].start_kind == "time") {
      if (!(st.start > before[j].start))
        is.error(n, fmt::format("{}: start = {}: not after the start of {} ({:g} s); stages run in the order given: "
                                "expected a start after {:g} s",
                                label, show(*n), stage_label(j, before[j].name), before[j].start, before[j].start));
      break;
    }
}

}  // namespace

void read_stages(toml::node* node, const toml::table& base, Scenario& s, const ReadScenario& read, Issues& is) {
  if (!node) return;
  toml::array* list = node->as_array();
  if (!list || !list->is_array_of_tables()) return is.error(node, "[stage]: expected [[stage]] tables");
  toml::table merged = base;
  merged.erase("stage");
  std::vector<Stage> stages;
  for (std::size_t k = 0; k < list->size(); ++k) {
    toml::table& t = *list->get(k)->as_table();
    if (auto* piston = merged.get_as<toml::table>("piston")) piston->erase("ramp");  // a ramp is its stage's own
    Stage st;
    if (const toml::node* n = t.get("name")) {
      if (n->is_string())
        st.name = n->as_string()->get();
      else
        is.error(n, fmt::format("[[stage]] {}: name = {}: expected a string", k + 1, show(*n)));
    }
    const std::string label = stage_label(k, st.name);
    read_start(t, label, k, stages, s.duration, st, is);
    stage_number(t, "hold", label, non_negative, "s", st.hold, is);
    const bool energy = stage_number(t, "settled_energy", label, positive, "J", st.settled_energy, is);
    const bool speed = stage_number(t, "piston_speed", label, positive, "m/s", st.piston_speed, is);
    if (energy && st.start_kind != "settled")
      is.warn(t.get("settled_energy"), fmt::format("{}: settled_energy is used with start = \"settled\" only", label));
    if (st.start_kind == "piston-slow" && !speed)
      is.error(&t, fmt::format("{}: piston_speed: missing; required with start = \"piston-slow\": expected a float "
                               "in (0, inf) (m/s), the piston speed below which the stage begins",
                               label));
    const std::size_t errors = is.errors.size();
    st.piston_start_given = t.at_path("piston.start_height").node() != nullptr;
    merge_sections(t, label, merged, is);  // moves the sections' values out of t
    if (is.errors.size() != errors) continue;
    Issues stage_issues{.source = is.source};
    Scenario staged = read(merged, stage_issues);
    for (auto& e : stage_issues.errors) {  // named by the stage, after the location of its value
      const std::string at = fmt::format(":{}:{}: ", e.line, e.column);
      const std::size_t after = e.line == UINT32_MAX ? std::string::npos : e.text.find(at);
      if (after == std::string::npos)
        e.text = label + ": " + e.text;
      else
        e.text.insert(after + at.size(), label + ": ");
      is.errors.push_back(std::move(e));
    }
    const Scenario& previous = stages.empty() ? s : *stages.back().scenario;
    if (st.start_kind == "piston-slow" && previous.piston_mode == "none")
      is.error(t.get("start"), fmt::format("{}: start = \"piston-slow\": no piston runs before this stage", label));
    st.scenario = std::make_shared<const Scenario>(std::move(staged));
    stages.push_back(std::move(st));
  }
  s.stages = std::move(stages);
}

std::string stages_toml(const Scenario& s) {
  const Schema& sc = schema();
  std::string out;
  const Scenario* previous = &s;
  for (const Stage& st : s.stages) {
    const Scenario& cur = *st.scenario;
    out += "\n[[stage]]\n";
    if (!st.name.empty()) out += fmt::format("name = {}\n", toml_text(st.name));
    if (st.start_kind == "time")
      out += fmt::format("start = {}  # [s]\n", toml_text(st.start));
    else if (st.start_kind != "after")
      out += fmt::format("start = {}\n", toml_text(st.start_kind));
    if (st.hold > 0) out += fmt::format("hold = {}  # [s]\n", toml_text(st.hold));
    if (st.settled_energy > 0) out += fmt::format("settled_energy = {}  # [J]\n", toml_text(st.settled_energy));
    if (st.piston_speed > 0) out += fmt::format("piston_speed = {}  # [m/s]\n", toml_text(st.piston_speed));
    // Every changeable key whose resolved value differs from the stage before, so that the resolved file read back
    // gives each stage's scenario again (keys resolved from others, such as a friction that follows [material], are
    // written as values).
    for (const Changeable& c : changeable()) {
      std::vector<std::string> items;
      if (c.section == "material") {
        if (cur.material.dlvo && (!previous->material.dlvo || write_inline_of(sc.dlvo, *cur.material.dlvo) !=
                                                                  write_inline_of(sc.dlvo, *previous->material.dlvo)))
          items.push_back("dlvo = " + write_inline_of(sc.dlvo, *cur.material.dlvo));
        for (const auto& f : sc.material.fields)
          if ((f.key == "adhesion" && !cur.material.dlvo) || f.key == "friction")
            if (f.write(cur.material) != f.write(previous->material))
              items.push_back(fmt::format("{} = {}", f.key, f.write(cur.material)));
      } else {
        const auto table = std::find_if(sc.tables.begin(), sc.tables.end(),
                                        [&](const auto& x) { return x.first == c.section; });
        for (const auto& f : table->second.fields) {
          if (std::find(c.keys.begin(), c.keys.end(), f.key) == c.keys.end() || !f.write) continue;
          if (f.relevant && !f.relevant(cur)) continue;
          if (f.key == "start_height" && !st.piston_start_given) continue;  // a piston it starts sits on the top
          if (f.key == "filter_resistance" && cur.filter_thickness > 0) continue;  // from thickness/permeability
          if (f.key == "ramp") {  // a stage's own, never carried over
            if (cur.piston_ramp > 0) items.push_back(fmt::format("{} = {}", f.key, f.write(cur)));
            continue;
          }
          if (f.write(cur) != f.write(*previous)) items.push_back(fmt::format("{} = {}", f.key, f.write(cur)));
        }
      }
      if (!items.empty()) out += fmt::format("{} = {{ {} }}\n", c.section, fmt::join(items, ", "));
    }
    previous = &cur;
  }
  return out;
}

}  // namespace sedem::loader_detail
