// The generic schema engine of the scenario loader: a table of keys (Field, TableSchema) with their types, units
// and ranges, reading and checking TOML values against it, and problems collected as file:line:column messages.
#pragma once
#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <map>
#include <string>
#include <string_view>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

namespace sedem::loader_detail {

constexpr double inf = std::numeric_limits<double>::infinity();

// True for nodes that come from a --set argument (their source path is "--set key=value").
bool from_set(const toml::source_region& r);

// Collected problems, each "location: message"; listed in file order when thrown.
struct Issues {
  struct Entry {
    std::uint32_t line, column;  // sort key; --set and unlocated entries go last
    std::string text;
  };
  std::string source;  // scenario name: the location of nodes without a source (tables created by --set)
  std::vector<Entry> errors = {}, warnings = {};

  void error(const toml::source_region& r, std::string_view what) { errors.push_back(entry(r, what)); }
  void error(const toml::node* n, std::string_view what) { error(n ? n->source() : toml::source_region{}, what); }
  void warn(const toml::node* n, std::string_view what) {
    warnings.push_back(entry(n ? n->source() : toml::source_region{}, what));
  }
  void error_text(std::string text) { errors.push_back({UINT32_MAX, 0, std::move(text)}); }
  void warn_text(std::string text) { warnings.push_back({UINT32_MAX, 0, std::move(text)}); }

  Entry entry(const toml::source_region& r, std::string_view what) const {
    if (!r.path) return {UINT32_MAX, 0, fmt::format("{}: {}", source, what)};
    if (from_set(r)) return {UINT32_MAX, 0, fmt::format("{}: {}", *r.path, what)};
    return {r.begin.line, r.begin.column, fmt::format("{}:{}:{}: {}", *r.path, r.begin.line, r.begin.column, what)};
  }
  static std::vector<std::string> sorted(std::vector<Entry> list) {
    std::stable_sort(list.begin(), list.end(), [](const Entry& a, const Entry& b) {
      return std::tie(a.line, a.column) < std::tie(b.line, b.column);
    });
    std::vector<std::string> texts;
    for (auto& e : list) texts.push_back(std::move(e.text));
    return texts;
  }
};

// A value as the user wrote it (numbers in shortest form).
std::string show(const toml::node& n);

// "[label] key", or "[key]" for a top-level table.
std::string subject(const std::string& label, std::string_view key);

// "did you mean 'k'?" for the closest known key, else the list of known keys.
std::string suggest(std::string_view key, const std::vector<std::string_view>& known);

// Allowed interval of a number; brackets "[]", "[)", "(]" or "()".
struct Range {
  double lo = -inf, hi = inf;
  std::string_view brackets = "()";
  std::string_view label = {};  // replaces the numeric text, e.g. "[-pi/2, pi/2]"

  bool contains(double v) const {
    return (brackets[0] == '[' ? v >= lo : v > lo) && (brackets[1] == ']' ? v <= hi : v < hi);
  }
  std::string text() const {
    return label.empty() ? fmt::format("{}{}, {}{}", brackets[0], lo, hi, brackets[1]) : std::string(label);
  }
};
constexpr Range positive{0, inf, "()"}, non_negative{0, inf, "[)"}, any_value{};
constexpr Range in(double lo, double hi, std::string_view brackets = "[]") { return {lo, hi, brackets}; }

// "dimensionless" for the unit "1", else the unit.
std::string_view unit_text(std::string_view unit);

template <class M>
struct is_vector : std::false_type {};
template <class E>
struct is_vector<std::vector<E>> : std::true_type {};

template <class M>
constexpr std::string_view type_name() {
  if constexpr (std::is_same_v<M, bool>)
    return "boolean";
  else if constexpr (std::is_same_v<M, std::string>)
    return "string";
  else if constexpr (std::is_same_v<M, std::vector<double>>)
    return "array of floats";
  else if constexpr (is_vector<M>::value)
    return "array of integers";
  else if constexpr (std::is_floating_point_v<M>)
    return "float";
  else
    return "integer";
}

// Reads one scalar into out; returns the complaint, empty when accepted. Integers are accepted as floats.
template <class M>
std::string read_scalar(const toml::node& n, M& out, const Range& r, std::string_view unit) {
  const std::string allowed = fmt::format("{} ({})", r.text(), unit_text(unit));
  if constexpr (std::is_same_v<M, bool>) {
    if (!n.is_boolean()) return "expected true or false";
    out = n.as_boolean()->get();
  } else if constexpr (std::is_same_v<M, std::string>) {
    if (!n.is_string()) return "expected a string";
    out = n.as_string()->get();
  } else if constexpr (std::is_floating_point_v<M>) {
    if (!n.is_number()) return "expected a number in " + allowed;
    const double v = n.is_integer() ? static_cast<double>(n.as_integer()->get()) : n.as_floating_point()->get();
    if (!std::isfinite(v)) return "expected a finite value in " + allowed;
    if (!r.contains(v)) return "expected a value in " + allowed;
    out = v;
  } else {
    if (!n.is_integer()) return "expected an integer in " + allowed;
    const std::int64_t v = n.as_integer()->get();
    if (!r.contains(static_cast<double>(v))) return "expected an integer in " + allowed;
    out = static_cast<M>(v);
  }
  return {};
}

// complain(node, key suffix such as "[2]", what was expected)
using Complain = std::function<void(const toml::node&, std::string_view, std::string_view)>;

template <class M>
void read_value(const toml::node& n, M& out, const Range& r, std::string_view unit, const Complain& complain) {
  if constexpr (is_vector<M>::value) {
    const toml::array* a = n.as_array();
    if (!a)
      return complain(n, "", fmt::format("expected an {}, each in {} ({})", type_name<M>(), r.text(), unit_text(unit)));
    M values(a->size());
    for (std::size_t i = 0; i < a->size(); ++i)
      if (auto why = read_scalar(*a->get(i), values[i], r, unit); !why.empty())
        complain(*a->get(i), fmt::format("[{}]", i), why);
    out = std::move(values);
  } else if (auto why = read_scalar(n, out, r, unit); !why.empty()) {
    complain(n, "", why);
  }
}

template <class M>
std::string toml_text(const M& v) {
  if constexpr (is_vector<M>::value) {
    std::vector<std::string> items;
    for (const auto& e : v) items.push_back(toml_text(e));
    return fmt::format("[{}]", fmt::join(items, ", "));
  } else if constexpr (std::is_same_v<M, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_same_v<M, std::string>) {
    std::string t = "\"";
    for (const unsigned char c : v)
      t += c == '"' || c == '\\'   ? fmt::format("\\{}", char(c))
           : c < 0x20 || c == 0x7f ? fmt::format("\\u{:04x}", c)
                                   : std::string(1, char(c));
    return t + "\"";
  } else if constexpr (std::is_floating_point_v<M>) {
    char buffer[32];  // shortest fixed and scientific texts that read back to v, exponent as in 5e-5; keep the shorter
    const std::string fixed = fmt::format("{}", v);
    std::string exponent(buffer, std::to_chars(buffer, buffer + sizeof buffer, v, std::chars_format::scientific).ptr);
    if (const auto e = exponent.find('e'); e != std::string::npos) {
      const std::size_t digits = exponent.find_first_not_of("+-0", e + 1);
      exponent = exponent.substr(0, e + 1) + (exponent[e + 1] == '-' ? "-" : "") +
                 (digits == std::string::npos ? "0" : exponent.substr(digits));
    }
    const std::string& t = exponent.size() < fixed.size() ? exponent : fixed;
    return t.find_first_of(".en") == std::string::npos ? t + ".0" : t;
  } else {
    return fmt::format("{}", v);
  }
}

// One key of one table of T.
template <class T>
struct Field {
  std::string_view key, type, unit;
  std::string range;  // allowed values as printed in messages and the reference
  std::string_view meaning;
  std::function<void(const toml::node&, T&, const Complain&)> read = {};
  std::function<std::string(const T&)> write = {};  // TOML text of the value; empty for input-only shorthands
  std::function<void(T&)> reset = {};               // back to the default
  std::string_view default_text = {};               // reference text replacing the written default (auto, none)
  std::function<bool(const T&)> relevant = {};  // false: not written; given anyway with a relevant_text: warned, reset
  std::string_view relevant_text = {};          // the condition in words, e.g. `kind = "mono"`
  bool required = false;                        // must be given while relevant

  Field when(std::function<bool(const T&)> pred, std::string_view text, bool is_required = false) && {
    relevant = std::move(pred), relevant_text = text, required = is_required;
    return std::move(*this);
  }
  Field written_if(std::function<bool(const T&)> pred) && {
    relevant = std::move(pred);
    return std::move(*this);
  }
  Field default_note(std::string_view text) && {
    default_text = text;
    return std::move(*this);
  }
};

template <class T, class M>
Field<T> field(std::string_view key, M T::*member, std::string_view unit, Range r, std::string_view meaning) {
  return {.key = key,
          .type = type_name<M>(),
          .unit = unit,
          .range = is_vector<M>::value ? "each in " + r.text() : r.text(),
          .meaning = meaning,
          .read = [=](const toml::node& n, T& t, const Complain& c) { read_value(n, t.*member, r, unit, c); },
          .write = [=](const T& t) { return toml_text(t.*member); },
          .reset = [=](T& t) { t.*member = T{}.*member; }};
}

template <class T, class M>  // boolean or string
Field<T> field(std::string_view key, M T::*member, std::string_view meaning) {
  Field<T> f = field(key, member, "", any_value, meaning);
  f.range = std::is_same_v<M, bool> ? "true, false" : "any";
  return f;
}

template <class T>
Field<T> choice(std::string_view key, std::string T::*member, const std::vector<std::string_view>& options,
                std::string_view meaning) {
  std::vector<std::string> quoted;
  for (auto o : options) quoted.push_back(fmt::format("\"{}\"", o));
  Field<T> f = field(key, member, meaning);
  f.range = fmt::format("one of {}", fmt::join(quoted, ", "));
  f.read = [options, expected = "expected " + f.range, member](const toml::node& n, T& t, const Complain& c) {
    const auto* s = n.as_string();
    if (!s || std::find(options.begin(), options.end(), s->get()) == options.end()) return c(n, "", expected);
    t.*member = s->get();
  };
  return f;
}

template <class T>
struct TableSchema {
  std::vector<Field<T>> fields;
  std::vector<std::pair<std::string_view, std::string_view>> subtables = {};  // key, meaning; read by the owner
};

// What a key takes, in words: "a float in (0, inf) (s)", "a string", "one of ...".
template <class T>
std::string expectation(const Field<T>& f) {
  if (f.range.starts_with("one of")) return f.range;
  if (f.type == "string" || f.type == "boolean") return fmt::format("a {}", f.type);
  return fmt::format("{} {} {} ({})", f.type.starts_with("array") ? "an" : "a", f.type,
                     f.type.starts_with("array") ? f.range : "in " + f.range, unit_text(f.unit));
}

template <class T>
void read_table(const toml::table& tbl, const std::string& label, const TableSchema<T>& ts, T& out, Issues& is) {
  std::vector<std::string_view> known;
  for (const auto& f : ts.fields) known.push_back(f.key);
  for (const auto& sub : ts.subtables) known.push_back(sub.first);
  for (auto&& [key, node] : tbl) {
    const auto f = std::find_if(ts.fields.begin(), ts.fields.end(), [&](const auto& f) { return f.key == key.str(); });
    if (f != ts.fields.end()) {
      f->read(node, out, [&](const toml::node& at, std::string_view suffix, std::string_view what) {
        is.error(&at, fmt::format("{}{} = {}: {}", subject(label, key.str()), suffix, show(at), what));
      });
    } else if (std::find(known.begin(), known.end(), key.str()) == known.end()) {
      is.error(key.source(), fmt::format("{}: unknown key; {}", subject(label, key.str()), suggest(key.str(), known)));
    }
  }
  for (const auto& f : ts.fields) {
    if (f.relevant_text.empty()) continue;
    const toml::node* given = tbl.get(f.key);
    if (given && !f.relevant(out)) {
      is.warn(given, fmt::format("{} = {}: ignored unless {}", subject(label, f.key), show(*given), f.relevant_text));
      f.reset(out);
    } else if (!given && f.required && f.relevant(out)) {
      is.error(&tbl, fmt::format("{}: missing; required when {}: expected {}", subject(label, f.key), f.relevant_text,
                                 expectation(f)));
    }
  }
}

// Why `path` cannot be read as a file ("no such file", "is a directory; expected a file", ...), empty if it can.
std::string unreadable_file(const std::string& path);

// The compiler-style excerpt of a located problem: the line's text (control bytes shown as '?') and a caret under
// `column`, each line indented, e.g. "\n    2 | duration = = 1\n      |            ^".
std::string excerpt(std::string_view text, std::uint32_t line, std::uint32_t column);

// The opening '[' (line, column) of an array value still open at the start of `line`, or {0, 0}.
std::pair<std::uint32_t, std::uint32_t> open_array_before(std::string_view text, std::uint32_t line);

// Records "file:line:column" of every value under `n`, by dotted key, into `where`.
void record_locations(const toml::node& n, const std::string& key, const std::string& source,
                      std::map<std::string, std::string>& where);

// The node as a table; otherwise an error "... = value: expected a table" and nullptr.
const toml::table* sub_table(const toml::node& n, const std::string& label, std::string_view key, Issues& is);

// The error for `second` given together with `first`, located at `second`.
void contradiction(Issues& is, const toml::table& t, const std::string& label, std::string_view first,
                   std::string_view second);

}  // namespace sedem::loader_detail
