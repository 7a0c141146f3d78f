// The cross-key resolve rules of the scenario loader: checks that span keys and tables, then the load-time defaults.
#pragma once
#include <toml++/toml.h>

#include "scenario/scenario.hpp"
#include "scenario/schema_engine.hpp"

namespace sedem::loader_detail {

// Checks that span keys and tables (insertion file, species sizes and amounts, packing, piston, profile times),
// then the load-time defaults (gap, skin, output, floor and piston friction/adhesion). Problems go to `is`.
void check_and_resolve(const toml::table& root, Scenario& s, Issues& is);

}  // namespace sedem::loader_detail
