// Aggregation: the members' summary.json into sweep.csv (one row per finished member) and ensemble.csv (mean,
// sample std and 95 % confidence half-width per point), with the ensemble statistics.
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <boost/math/distributions/students_t.hpp>

#include "app/sweep_internal.hpp"
#include "io/atomic_file.hpp"
#include "io/csv.hpp"
#include "scenario/sedem_schema.hpp"

namespace sedem::app {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

}  // namespace

namespace sweep_detail {
namespace {

// A text cell: as is, or quoted (a quote doubled) when it holds a comma, a quote, a line break or edge spaces.
std::string csv_cell(const std::string& s) {
  const bool quote =
      s.find_first_of(",\"\r\n") != std::string::npos || (!s.empty() && (s.front() == ' ' || s.back() == ' '));
  if (!quote) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// Text cells, then numbers formatted by io::csv_row.
std::string mixed_row(const std::vector<std::string>& cells, const std::vector<double>& numbers) {
  std::string row = fmt::format("{}", fmt::join(cells, ","));
  if (numbers.empty()) return row + "\n";
  return (cells.empty() ? "" : row + ",") + io::csv_row(numbers);
}

}  // namespace

// The numbers that sweep.csv takes from a member's summary.json: every numeric entry of "final" in its order, then
// wall_seconds and mean_dt of the top level, each named "key[unit]" from the summary's "units" (bare when a
// summary written before units has none).
std::vector<std::pair<std::string, double>> summary_numbers(const Json& summary) {
  const Json no_units = Json::object();
  const Json& units = summary.contains("units") && summary["units"].is_object() ? summary["units"] : no_units;
  auto named = [](const std::string& key, const Json& table) {
    if (table.is_object() && table.contains(key) && table[key].is_string())
      return io::csv_column(key, table[key].get<std::string>());
    return key;
  };
  std::vector<std::pair<std::string, double>> out;
  if (summary.contains("final") && summary["final"].is_object())
    for (const auto& [key, value] : summary["final"].items())
      if (value.is_number()) out.emplace_back(named(key, units.value("final", no_units)), value.get<double>());
  for (const char* key : {"wall_seconds", "mean_dt"})
    if (summary.contains(key) && summary[key].is_number())
      out.emplace_back(named(key, units), summary[key].get<double>());
  return out;
}

// Writes sweep.csv (one row per finished member) and ensemble.csv (one row per point: n and the mean, sample std
// and 95 % confidence half-width of every numeric column over the point's finished seeds).
void write_aggregates(const fs::path& dir, const std::vector<Parameter>& params, const std::vector<Member>& members,
                      const std::map<std::size_t, std::vector<std::pair<std::string, double>>>& finished,
                      std::size_t point_count) {
  std::vector<std::string> columns;  // union over members, in order of first appearance
  for (const auto& [index, numbers] : finished)
    for (const auto& [key, value] : numbers)
      if (std::find(columns.begin(), columns.end(), key) == columns.end()) columns.push_back(key);
  auto value_of = [](const std::vector<std::pair<std::string, double>>& numbers, const std::string& key) {
    const auto it = std::find_if(numbers.begin(), numbers.end(), [&](const auto& kv) { return kv.first == key; });
    return it == numbers.end() ? std::optional<double>() : std::optional<double>(it->second);
  };

  std::vector<std::string> header;
  for (const auto& p : params) header.push_back(io::csv_column(p.key, loader_detail::key_unit(p.key)));
  header.insert(header.end(), {io::csv_column("seed", "1"), io::csv_column("member", "text")});
  header.insert(header.end(), columns.begin(), columns.end());
  std::string sweep_csv = io::csv_header(header);
  for (const auto& [index, numbers] : finished) {
    const Member& m = members[index];
    std::vector<std::string> cells;
    for (const auto& v : m.values) cells.push_back(csv_cell(v));
    cells.push_back(std::to_string(m.seed));
    cells.push_back(csv_cell(m.dir.generic_string()));
    std::vector<double> row;
    for (const auto& c : columns) row.push_back(value_of(numbers, c).value_or(kNaN));
    sweep_csv += mixed_row(cells, row);
  }
  io::write_file_atomic(dir / "sweep.csv", sweep_csv);

  header.assign({});
  for (const auto& p : params) header.push_back(io::csv_column(p.key, loader_detail::key_unit(p.key)));
  header.push_back(io::csv_column("n", "1"));
  for (const auto& c : columns) {
    const std::string bare(io::csv_bare_name(c)), unit(io::csv_unit(c));
    for (const char* suffix : {"_mean", "_std", "_ci95"})
      header.push_back(unit.empty() ? bare + suffix : io::csv_column(bare + suffix, unit));
  }
  std::string ensemble_csv = io::csv_header(header);
  for (std::size_t point = 0; point < point_count; ++point) {
    const Member* first = nullptr;
    std::vector<const std::vector<std::pair<std::string, double>>*> rows;
    for (const auto& [index, numbers] : finished)
      if (members[index].point == point) rows.push_back(&numbers);
    for (const auto& m : members)
      if (m.point == point) {
        first = &m;
        break;
      }
    std::vector<std::string> cells;
    for (const auto& v : first->values) cells.push_back(csv_cell(v));
    std::vector<double> numbers{static_cast<double>(rows.size())};
    for (const auto& c : columns) {
      std::vector<double> values;  // the members that report this column
      for (const auto* r : rows)
        if (const auto v = value_of(*r, c)) values.push_back(*v);
      const EnsembleStats s = ensemble_stats(values);
      numbers.insert(numbers.end(), {s.mean, s.std, s.ci95});
    }
    ensemble_csv += mixed_row(cells, numbers);
  }
  io::write_file_atomic(dir / "ensemble.csv", ensemble_csv);
}

}  // namespace sweep_detail

double student_t95(int dof) {
  if (dof < 1) return kNaN;
  // t_{0.975, dof}: the upper 2.5 % point of Student's t (Boost.Math).
  return boost::math::quantile(boost::math::complement(boost::math::students_t(dof), 0.025));
}

EnsembleStats ensemble_stats(std::span<const double> values) {
  const std::size_t n = values.size();
  if (n == 0) return {kNaN, kNaN, kNaN};
  double sum = 0;
  for (double v : values) sum += v;
  const double mean = sum / static_cast<double>(n);
  if (n == 1) return {mean, kNaN, kNaN};
  double squares = 0;
  for (double v : values) squares += (v - mean) * (v - mean);
  const double sd = std::sqrt(squares / static_cast<double>(n - 1));
  return {mean, sd, student_t95(static_cast<int>(n - 1)) * sd / std::sqrt(static_cast<double>(n))};
}

}  // namespace sedem::app
