// CSV formatting with fmt and the insertion-file reader, parsed with std::from_chars (locale-independent).
#include "io/csv.hpp"

#include <algorithm>
#include <array>
#include <cassert>
#include <charconv>
#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <optional>
#include <string_view>
#include <system_error>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.hpp"

namespace sedem::io {

std::string csv_row(std::span<const double> values) { return fmt::format("{:.10g}\n", fmt::join(values, ",")); }

std::string csv_header(std::span<const std::string> names) {
  for ([[maybe_unused]] const auto& name : names) assert(name.find_first_of(",\"\r\n") == std::string::npos);
  return fmt::format("{}\n", fmt::join(names, ","));
}

std::string csv_column(std::string_view name, std::string_view unit) {
  assert(!unit.empty() && unit.find_first_of(",\"[]\r\n") == std::string_view::npos);
  return fmt::format("{}[{}]", name, unit);
}

std::string_view csv_bare_name(std::string_view cell) {
  if (!cell.ends_with(']')) return cell;
  const auto open = cell.rfind('[');
  return open == std::string_view::npos ? cell : cell.substr(0, open);
}

std::string_view csv_unit(std::string_view cell) {
  const std::string_view bare = csv_bare_name(cell);
  return bare.size() == cell.size() ? std::string_view{} : cell.substr(bare.size() + 1, cell.size() - bare.size() - 2);
}

namespace {

// The columns read, by header name: x, y, z, radius required, species optional; the others are ignored.
constexpr std::array<std::string_view, 5> column_names{"x", "y", "z", "radius", "species"};
constexpr std::size_t species_column = 4;
constexpr std::string_view expected_header =
    "the columns x, y, z, radius (metres; in any order, a unit written as x[m]), species optional, others ignored";
constexpr std::size_t max_reported_errors = 20;

std::string_view trim(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

std::vector<std::string_view> split_fields(std::string_view line) {
  std::vector<std::string_view> fields;
  for (std::size_t start = 0;;) {
    const auto comma = line.find(',', start);
    fields.push_back(trim(line.substr(start, comma - start)));
    if (comma == std::string_view::npos) return fields;
    start = comma + 1;
  }
}

// The field as it appears in the file, shortened so one bad row cannot flood the message; control bytes and bytes
// above 0x7e (a binary file) are shown as \xNN, never sent raw to the terminal.
std::string as_shown(std::string_view field) {
  constexpr std::size_t max_chars = 40;
  std::string shown;
  for (const unsigned char c : field.substr(0, max_chars))
    shown += c < 0x20 || c > 0x7e ? fmt::format("\\x{:02x}", c) : std::string(1, static_cast<char>(c));
  return fmt::format("\"{}{}\"", shown, field.size() > max_chars ? "..." : "");
}

// Parses the whole field; a leading '+' is accepted. nullopt with error set when it is not a number.
std::optional<double> parse_double(std::string_view field, std::string& error) {
  auto s = field;
  if (s.size() > 1 && s.front() == '+' && s[1] != '-') s.remove_prefix(1);
  double value = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), value);
  if (end != s.data() + s.size() || s.empty() || (ec != std::errc{} && ec != std::errc::result_out_of_range)) {
    error = "is not a number";
    return std::nullopt;
  }
  if (ec == std::errc::result_out_of_range) {
    error = "is out of the double range";
    return std::nullopt;
  }
  return value;
}

// Where each read column sits in a row (position in the header), and the header's width.
struct Layout {
  std::array<std::size_t, 5> position{};
  std::size_t columns = 0;
  std::string header;  // as written, for the column-count message
};

class RowParser {
 public:
  RowParser(std::string file, ParticleCsv& out, Layout layout, std::span<const std::string> species_names)
      : file_(std::move(file)), out_(out), layout_(std::move(layout)), species_names_(species_names) {}

  void parse(std::size_t line_number, std::string_view line) {
    line_ = line_number;
    const auto fields = split_fields(line);
    if (fields.size() != layout_.columns) {
      fail(fmt::format("{} columns", fields.size()), fmt::format("{} ({})", layout_.columns, layout_.header));
      return;
    }
    std::array<double, 4> v{};
    bool is_ok = true;
    for (std::size_t c = 0; c < 4; ++c) {
      const std::string_view text = fields[layout_.position[c]];
      std::string error;
      const auto value = parse_double(text, error);
      if (!value) {
        fail(fmt::format("{} = {} {}", column_names[c], as_shown(text), error), "a finite number [m]");
        is_ok = false;
      } else if (!std::isfinite(*value)) {
        fail(fmt::format("{} = {} is not finite", column_names[c], as_shown(text)), "a finite number [m]");
        is_ok = false;
      } else if (c == 3 && *value <= 0.0) {
        fail(fmt::format("radius = {} is not positive", as_shown(text)), "radius > 0 [m]");
        is_ok = false;
      }
      v[c] = value.value_or(0.0);
    }
    std::int32_t species = 0;
    if (out_.has_species && !parse_species(fields[layout_.position[species_column]], species)) is_ok = false;
    if (!is_ok) return;
    out_.x.push_back(v[0]);
    out_.y.push_back(v[1]);
    out_.z.push_back(v[2]);
    out_.radius.push_back(v[3]);
    out_.species.push_back(species);
    out_.line.push_back(line_);
  }

  // An index >= 0, or the name of a [[species]] entry (its index then).
  bool parse_species(std::string_view field, std::int32_t& species) {
    const auto [end, ec] = std::from_chars(field.data(), field.data() + field.size(), species);
    if (!field.empty() && end == field.data() + field.size() && ec == std::errc{}) {
      if (species >= 0) return true;
      fail(fmt::format("species = {} is negative", as_shown(field)), "an integer >= 0");
      return false;
    }
    const auto named = std::find(species_names_.begin(), species_names_.end(), field);
    if (named != species_names_.end()) {
      species = static_cast<std::int32_t>(named - species_names_.begin());
      return true;
    }
    std::vector<std::string> quoted;
    for (const auto& name : species_names_) quoted.push_back(fmt::format("\"{}\"", name));
    fail(fmt::format("species = {} is not an integer{}", as_shown(field), quoted.empty() ? "" : " or a species name"),
         quoted.empty() ? std::string("an integer in [0, 2147483647]")
                        : fmt::format("an integer in [0, 2147483647] or one of {}", fmt::join(quoted, ", ")));
    return false;
  }

  void fail(const std::string& what, const std::string& expected) {
    ++error_count_;
    if (errors_.size() < max_reported_errors)
      errors_.push_back(fmt::format("{}:{}: {}: expected {}", file_, line_, what, expected));
  }

  std::vector<std::string> problems() {
    if (error_count_ > errors_.size())
      errors_.push_back(fmt::format("{}: {} more bad rows not shown", file_, error_count_ - errors_.size()));
    return std::move(errors_);
  }

 private:
  std::string file_;
  ParticleCsv& out_;
  Layout layout_;
  std::span<const std::string> species_names_;
  std::size_t line_ = 0, error_count_ = 0;
  std::vector<std::string> errors_;
};

constexpr std::size_t missing = std::numeric_limits<std::size_t>::max();

// Finds the read columns in the header by name; a trailing unit "[m]" is accepted on the lengths ("[1]" or "[-]"
// on species). Returns what is wrong with the header, empty when it is usable.
std::string read_header(std::string_view line, Layout& layout) {
  const auto names = split_fields(line);
  layout.position.fill(missing);
  layout.columns = names.size();
  layout.header = std::string(line);
  for (std::size_t k = 0; k < names.size(); ++k) {
    std::string_view name = names[k], unit;
    if (const auto open = name.find('['); open != std::string_view::npos && name.ends_with(']')) {
      unit = trim(name.substr(open + 1, name.size() - open - 2));
      name = trim(name.substr(0, open));
    }
    const auto c = static_cast<std::size_t>(std::find(column_names.begin(), column_names.end(), name) -
                                            column_names.begin());
    if (c == column_names.size()) continue;  // a column sedem does not read
    if (layout.position[c] != missing) return fmt::format("column {} appears twice", name);
    const bool is_length = c != species_column;
    if (!unit.empty() && (is_length ? unit != "m" : unit != "1" && unit != "-"))
      return fmt::format("column {} has the unit [{}]; sedem reads {}", names[k], unit,
                         is_length ? "metres, [m]" : "an index or a name, [1]");
    layout.position[c] = k;
  }
  for (std::size_t c = 0; c < species_column; ++c)
    if (layout.position[c] == missing) return fmt::format("no column {}", column_names[c]);
  return {};
}

}  // namespace

ParticleCsvParse parse_particle_csv(const std::filesystem::path& path, std::span<const std::string> species_names) {
  const auto file = path.string();
  ParticleCsvParse result;
  Layout layout;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    result.problems.push_back(fmt::format("{}: cannot open particle file: expected a readable CSV file", file));
    return result;
  }
  std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  if (in.bad()) {
    result.problems.push_back(fmt::format("{}: cannot read particle file: expected a readable CSV file", file));
    return result;
  }

  std::string_view rest = text;
  if (rest.starts_with("\xEF\xBB\xBF")) rest.remove_prefix(3);
  auto next_line = [&rest] {
    const auto eol = rest.find('\n');
    const auto line = rest.substr(0, eol);
    rest = eol == std::string_view::npos ? std::string_view{} : rest.substr(eol + 1);
    return line;
  };

  ParticleCsv& out = result.particles;
  const std::string_view header_line = trim(next_line());
  const std::string header_problem = read_header(header_line, layout);
  const bool is_header_ok = header_problem.empty();
  if (!is_header_ok)
    result.problems.push_back(fmt::format("{}:1: header {}: {}: expected {}", file, as_shown(header_line),
                                          header_problem, expected_header));
  out.has_species = is_header_ok && layout.position[species_column] != missing;

  RowParser parser(file, out, layout, species_names);
  for (std::size_t line_number = 2; !rest.empty(); ++line_number) {
    const auto line = next_line();
    if (trim(line).empty()) continue;
    ++result.rows;
    if (is_header_ok) parser.parse(line_number, line);
  }
  if (!is_header_ok) return result;
  result.problems = parser.problems();
  if (result.problems.empty() && result.rows == 0)
    result.problems.push_back(fmt::format("{}: no particle rows after the header: expected at least one row", file));
  return result;
}

ParticleCsv read_particle_csv(const std::filesystem::path& path, std::span<const std::string> species_names) {
  ParticleCsvParse result = parse_particle_csv(path, species_names);
  if (!result.problems.empty()) throw InputError(std::move(result.problems));
  return std::move(result.particles);
}

}  // namespace sedem::io
