// TOML scenario → validated, fully resolved Scenario. One schema drives parsing, validation, the resolved writer
// and the parameter reference; every problem is collected and thrown as one InputError (STYLE.md "Bad input").
#pragma once
#include <string>
#include <string_view>
#include <vector>

#include "scenario/scenario.hpp"

namespace sedem {

struct LoadResult {
  Scenario scenario;
  std::vector<std::string> warnings;  // legal but suspicious input, formatted like the errors
};

// Reads and validates a scenario file. overrides are `dotted.key=value` strings from --set
// (e.g. "material.adhesion=100", "species.0.radius=2.5e-5"), applied before validation.
// Throws InputError listing every problem (file:line:column: [table] key = value: expected ...).
LoadResult load_scenario(const std::string& path, const std::vector<std::string>& overrides = {});

// As load_scenario, from text; source_name stands for the file in messages and for resolving relative paths.
LoadResult load_scenario_string(std::string_view toml_text, const std::string& source_name,
                                const std::vector<std::string>& overrides = {});

// The scenario as TOML with every default filled in; loading it back gives an identical Scenario.
std::string to_resolved_toml(const Scenario& s);

// Markdown table of every key: table.key | type | unit | default | allowed range | meaning.
std::string scenario_reference_markdown();

}  // namespace sedem
