// The reader of a scenario's [[stage]] tables (scenario/stages.cpp), called by the loader after the base scenario.
#pragma once
#include <functional>
#include <string>
#include <vector>

#include "scenario/scenario.hpp"
#include "scenario/schema_engine.hpp"

namespace sedem::loader_detail {

// The whole scenario from a TOML root (the loader's reader, with its cross-key rules).
using ReadScenario = std::function<Scenario(const toml::table&, Issues&)>;

// Each [[stage]] of `node` (the root's "stage" entry; null: none) into s.stages: its own keys checked, its sections
// merged into the scenario so far (base: the root of s, every --set applied) and read by `read`. Only the keys that
// may change during a run are accepted; every problem goes to `is`. The stages' values are moved out of `node`.
void read_stages(toml::node* node, const toml::table& base, Scenario& s, const ReadScenario& read, Issues& is);

// The [[stage]] tables of the resolved scenario: each stage's own keys and every changeable key whose resolved value
// differs from the stage before (read back, they give the same stage scenarios).
std::string stages_toml(const Scenario& s);

// { key = value, ... } of every written key of t.
template <class T>
std::string write_inline_of(const TableSchema<T>& ts, const T& t) {
  std::vector<std::string> items;
  for (const auto& f : ts.fields)
    if (f.write && (!f.relevant || f.relevant(t))) items.push_back(fmt::format("{} = {}", f.key, f.write(t)));
  return fmt::format("{{ {} }}", fmt::join(items, ", "));
}

}  // namespace sedem::loader_detail
