// The resolved-TOML writer (every default filled in) and the Markdown parameter reference, both from the schema.
#include <fmt/format.h>

#include <algorithm>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "scenario/loader.hpp"
#include "scenario/sedem_schema.hpp"
#include "scenario/stages.hpp"

namespace sedem {
namespace {

using namespace loader_detail;

template <class T>
std::vector<std::pair<std::string_view, std::string>> written(const TableSchema<T>& ts, const T& t) {
  std::vector<std::pair<std::string_view, std::string>> items;
  for (const auto& f : ts.fields)
    if (f.write && (!f.relevant || f.relevant(t))) items.emplace_back(f.key, f.write(t));
  return items;
}

template <class T>
std::string write_block(std::string_view header, const TableSchema<T>& ts, const T& t) {
  std::string out = fmt::format("\n{}\n", header);
  for (const auto& [key, text] : written(ts, t)) {
    const auto f = std::find_if(ts.fields.begin(), ts.fields.end(), [&](const auto& f) { return f.key == key; });
    out += f->unit.empty() || f->unit == "1" ? fmt::format("{} = {}\n", key, text)
                                             : fmt::format("{} = {}  # [{}]\n", key, text, f->unit);
  }
  return out;
}

template <class T>
std::string write_inline(const TableSchema<T>& ts, const T& t,
                         std::vector<std::pair<std::string_view, std::string>> extra = {}) {
  std::vector<std::string> items;
  for (const auto& [key, text] : written(ts, t)) items.push_back(fmt::format("{} = {}", key, text));
  for (const auto& [key, text] : extra) items.push_back(fmt::format("{} = {}", key, text));
  return fmt::format("{{ {} }}", fmt::join(items, ", "));
}

std::string material_inline(const Material& m) {
  if (!m.dlvo) return write_inline(schema().material, m);
  return write_inline(schema().material, m, {{"dlvo", write_inline(schema().dlvo, *m.dlvo)}});
}

std::string cell(std::string text) {
  for (std::size_t p = text.find('|'); p != std::string::npos; p = text.find('|', p + 2)) text.replace(p, 1, "\\|");
  return text;
}

template <class T>
std::string reference_rows(const std::string& prefix, const TableSchema<T>& ts) {
  const T defaults{};
  std::string out;
  for (const auto& f : ts.fields) {
    const std::string def = !f.default_text.empty() ? std::string(f.default_text) : f.write ? f.write(defaults) : "–";
    const std::string meaning =
        f.relevant_text.empty() ? std::string(f.meaning) : fmt::format("{} (used when {})", f.meaning, f.relevant_text);
    out += fmt::format("| `{}{}` | {} | {} | {} | {} | {} |\n", prefix, f.key, f.type, f.unit.empty() ? "–" : f.unit,
                       cell(def), cell(f.range), cell(meaning));
  }
  for (const auto& [key, meaning] : ts.subtables)
    out += fmt::format("| `{}{}` | table | – | – | – | {} |\n", prefix, key, cell(std::string(meaning)));
  return out;
}

}  // namespace

std::string to_resolved_toml(const Scenario& s) {
  const Schema& sc = schema();
  std::string out = fmt::format("# sedem scenario, every default resolved{}\n",
                                s.source_file.empty() ? "" : " (from " + s.source_file + ")");
  for (const auto& [name, table] : sc.tables) {
    if (name == "material") {
      out += write_block("[material]", sc.material, s.material);
      if (s.material.dlvo) out += write_block("[material.dlvo]", sc.dlvo, *s.material.dlvo);
    } else if (name == "species") {
      for (const auto& sp : s.species) {
        out += write_block("[[species]]", sc.species, sp);
        out += "distribution = " + write_inline(sc.distribution, sp.distribution) + "\n";
        if (material_inline(sp.material) != material_inline(s.material))
          out += "material = " + material_inline(sp.material) + "\n";
      }
    } else {
      out += write_block("[" + name + "]", table, s);
    }
  }
  return out + stages_toml(s);
}

std::string scenario_reference_markdown() {
  const Schema& sc = schema();
  std::string out =
      "| key | type | unit | default | allowed range | meaning |\n"
      "|---|---|---|---|---|---|\n";
  for (const auto& [name, table] : sc.tables) {
    if (name == "material") {
      out += reference_rows("material.", sc.material) + reference_rows("material.dlvo.", sc.dlvo);
    } else if (name == "species") {
      out += reference_rows("species[].", sc.species) + reference_rows("species[].distribution.", sc.distribution);
    } else {
      out += reference_rows(name + ".", table);
    }
  }
  return out;
}

}  // namespace sedem
