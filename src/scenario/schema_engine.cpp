// The non-template parts of the schema engine: located messages, value display, key suggestions and the
// table helpers shared by the readers.
#include "scenario/schema_engine.hpp"
#include "core/edit_distance.hpp"

#include <filesystem>
#include <numeric>
#include <sstream>

namespace sedem::loader_detail {

bool from_set(const toml::source_region& r) { return r.path && r.path->starts_with("--set "); }

std::string subject(const std::string& label, std::string_view key) {
  return label.empty() ? fmt::format("[{}]", key) : fmt::format("[{}] {}", label, key);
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

std::string unreadable_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (st.type() == fs::file_type::not_found || st.type() == fs::file_type::none) return "no such file";
  if (ec) return "cannot read it: " + ec.message();
  if (st.type() == fs::file_type::directory) return "is a directory; expected a file";
  if (st.type() != fs::file_type::regular) return "is not a regular file (a FIFO, socket or device); expected a file";
  return {};
}

std::string excerpt(std::string_view text, std::uint32_t line, std::uint32_t column) {
  std::size_t begin = 0;
  for (std::uint32_t l = 1; l < line && begin != std::string_view::npos; ++l) {
    begin = text.find('\n', begin);
    if (begin != std::string_view::npos) ++begin;
  }
  if (line == 0 || begin == std::string_view::npos || begin > text.size()) return {};
  std::string_view raw = text.substr(begin, text.find('\n', begin) - begin);
  if (!raw.empty() && raw.back() == '\r') raw.remove_suffix(1);
  constexpr std::size_t max_shown = 160;
  std::string shown;
  for (const unsigned char c : raw.substr(0, max_shown))
    shown += c == '\t' ? ' ' : (c < 0x20 || c == 0x7f) ? '?' : char(c);
  if (raw.size() > max_shown) shown += "...";
  const std::string number = std::to_string(line);
  // The caret counts characters (UTF-8 continuation bytes take no column), as the parser does.
  std::size_t width = 0, chars = 0;
  for (std::size_t i = 0; i < shown.size() && chars + 1 < column; ++i, ++width)
    if ((static_cast<unsigned char>(shown[i]) & 0xC0) != 0x80) ++chars;
  while (width < shown.size() && (static_cast<unsigned char>(shown[width]) & 0xC0) == 0x80) ++width;
  std::size_t caret = 0;
  for (std::size_t i = 0; i < width; ++i) caret += (static_cast<unsigned char>(shown[i]) & 0xC0) != 0x80;
  return fmt::format("\n    {} | {}\n    {} | {}^", number, shown, std::string(number.size(), ' '),
                     std::string(caret, ' '));
}

std::pair<std::uint32_t, std::uint32_t> open_array_before(std::string_view text, std::uint32_t line) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> open;  // value brackets not yet closed
  std::uint32_t l = 1, col = 0;
  bool line_start = true;  // nothing but blanks so far on this line
  for (std::size_t i = 0; i < text.size() && l < line; ++i) {
    const char c = text[i];
    ++col;
    if (c == '\n') {
      ++l, col = 0, line_start = true;
      continue;
    }
    if (c == '#') {  // a comment to the end of the line
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {  // a one-line string (multi-line strings are rare in scenarios)
      while (i + 1 < text.size() && text[i + 1] != c && text[i + 1] != '\n') {
        if (c == '"' && text[i + 1] == '\\') ++i, ++col;
        ++i, ++col;
      }
      if (i + 1 < text.size() && text[i + 1] == c) ++i, ++col;
      line_start = false;
      continue;
    }
    if (c == '[' && line_start && open.empty()) {  // a table header: skip it
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '[') open.emplace_back(l, col);
    if (c == ']' && !open.empty()) open.pop_back();
    if (c != ' ' && c != '\t' && c != '\r') line_start = false;
  }
  return open.empty() ? std::pair<std::uint32_t, std::uint32_t>{0, 0} : open.front();
}

void record_locations(const toml::node& n, const std::string& key, const std::string& source,
                      std::map<std::string, std::string>& where) {
  const toml::source_region& r = n.source();
  if (!key.empty())
    where[key] = !r.path       ? source
                 : from_set(r) ? std::string(*r.path)
                               : fmt::format("{}:{}:{}", *r.path, r.begin.line, r.begin.column);
  if (const auto* t = n.as_table())
    for (auto&& [k, v] : *t)
      record_locations(v, key.empty() ? std::string(k.str()) : key + "." + std::string(k.str()), source, where);
  else if (const auto* a = n.as_array())
    for (std::size_t i = 0; i < a->size(); ++i)
      record_locations(*a->get(i), fmt::format("{}.{}", key, i), source, where);
}

}  // namespace sedem::loader_detail
