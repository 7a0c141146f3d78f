// The non-template parts of the schema engine: located messages, value display, key suggestions and the
// table helpers shared by the readers.
#include "scenario/schema_engine.hpp"

#include <numeric>
#include <sstream>

namespace sedem::loader_detail {

bool from_set(const toml::source_region& r) { return r.path && r.path->starts_with("--set "); }

std::string subject(const std::string& label, std::string_view key) {
  return label.empty() ? fmt::format("[{}]", key) : fmt::format("[{}] {}", label, key);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] != b[j - 1])});
      diagonal = up;
    }
  }
  return row[b.size()];
}

std::string suggest(std::string_view key, const std::vector<std::string_view>& known) {
  const auto best = std::min_element(known.begin(), known.end(),
                                     [&](auto a, auto b) { return edit_distance(key, a) < edit_distance(key, b); });
  if (best != known.end() && edit_distance(key, *best) <= std::max<std::size_t>(2, key.size() / 2))
    return fmt::format("did you mean '{}'?", *best);
  return fmt::format("known keys: {}", fmt::join(known, ", "));
}

std::string_view unit_text(std::string_view unit) { return unit == "1" ? "dimensionless" : unit; }

// A value as the user wrote it (numbers in shortest form).
std::string show(const toml::node& n) {
  return n.visit([](const auto& v) -> std::string {
    using V = std::remove_cvref_t<decltype(v)>;
    if constexpr (std::is_same_v<V, toml::table>) {
      return "{...}";
    } else if constexpr (std::is_same_v<V, toml::array>) {
      std::vector<std::string> items;
      for (const auto& e : v) items.push_back(show(e));
      return fmt::format("[{}]", fmt::join(items, ", "));
    } else if constexpr (std::is_same_v<V, toml::value<toml::date>> || std::is_same_v<V, toml::value<toml::time>> ||
                         std::is_same_v<V, toml::value<toml::date_time>>) {
      std::ostringstream os;
      os << v;
      return os.str();
    } else {
      return toml_text(v.get());
    }
  });
}

const toml::table* sub_table(const toml::node& n, const std::string& label, std::string_view key, Issues& is) {
  if (const auto* t = n.as_table()) return t;
  is.error(&n, fmt::format("{} = {}: expected a table", subject(label, key), show(n)));
  return nullptr;
}

void contradiction(Issues& is, const toml::table& t, const std::string& label, std::string_view first,
                   std::string_view second) {
  is.error(t.get(second), fmt::format("{} = {}: contradicts {}; give one of them", subject(label, second),
                                      show(*t.get(second)), first));
}

}  // namespace sedem::loader_detail
