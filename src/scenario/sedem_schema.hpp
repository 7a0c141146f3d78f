// The sedem schema: the key table of every scenario table ([run] ... [piston], [material], [material.dlvo],
// [[species]] and its distribution), built once; read by the loader, the resolve rules and the writers.
#pragma once
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scenario/scenario.hpp"
#include "scenario/schema_engine.hpp"

namespace sedem::loader_detail {

constexpr double packing_limit = 0.64;  // random close packing: a larger solids fraction cannot be inserted [1]
constexpr double max_sigma_ln = 3;      // lognormal sigma of ln r: e^3 = 20 is already a geometric std of 20x [1]

struct Schema {
  std::vector<std::pair<std::string, TableSchema<Scenario>>> tables;  // file order; material, species have their own
  TableSchema<Material> material;
  TableSchema<DlvoParams> dlvo;
  TableSchema<Species> species;
  TableSchema<SizeDistribution> distribution;
};

// The schema, built on first use.
const Schema& schema();

// The unit of a dotted key as --set names it ("material.adhesion" -> "N/m", "species.0.radius" -> "m"; "1" when
// dimensionless), "text" for a string, boolean or unknown key.
std::string key_unit(std::string_view dotted_key);

}  // namespace sedem::loader_detail
