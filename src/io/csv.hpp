// CSV text: deterministic row and header formatting for outputs, and the reader of the particle insertion file
// (columns x, y, z, radius and optionally species, found by header name).
#pragma once
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sedem::io {

// Values as "{:.10g}" joined by ',', ending in '\n': the same numbers always give the same text.
std::string csv_row(std::span<const double> values);
// Names joined by ',', ending in '\n'. Names must not contain ',', '"' or line breaks.
std::string csv_header(std::span<const std::string> names);

// A header cell of an output file: "name[unit]", with unit "1" for a dimensionless column and "text" for a text
// column (README, Outputs). pandas and numpy read such headers with no arguments.
std::string csv_column(std::string_view name, std::string_view unit);
// The name of a header cell without a trailing "[...]" ("z[m]" -> "z", "z" -> "z").
std::string_view csv_bare_name(std::string_view cell);
// The unit of a header cell ("z[m]" -> "m"), empty when it has none.
std::string_view csv_unit(std::string_view cell);

// Particles read from an insertion file, in file order. species is all zeros when the column is absent.
struct ParticleCsv {
  std::vector<double> x, y, z, radius;  // [m]
  std::vector<std::int32_t> species;
  std::vector<std::size_t> line;  // line of each row in the file (1 = header)
  bool has_species = false;
  std::size_t size() const { return x.size(); }
};

// Reads a file whose first line names the columns: x, y, z, radius required, species optional, in any order, each
// name with an optional unit suffix ("x[m]"; metres only); other columns are ignored, so a run's particles_final.csv
// is accepted. Blank lines are skipped, CRLF and a UTF-8 BOM are accepted. A species is an index >= 0 or one of
// `species_names` (its index). Throws InputError listing every bad row as "file:LINE: <what is wrong>: expected ..."
// (column count, non-number, non-finite, radius <= 0, species neither an index nor a name), or when the file cannot
// be read, has a header without the required columns, or no rows.
ParticleCsv read_particle_csv(const std::filesystem::path& path, std::span<const std::string> species_names = {});

// What read_particle_csv reads, without throwing: the rows that parse (none after a header it does not recognise),
// the number of non-blank lines after the first (parsed or not), and the messages read_particle_csv would throw,
// in its order (empty for a good file). The scenario loader uses it for the row count and the radii.
struct ParticleCsvParse {
  ParticleCsv particles;
  std::size_t rows = 0;
  std::vector<std::string> problems;
};
ParticleCsvParse parse_particle_csv(const std::filesystem::path& path, std::span<const std::string> species_names = {});

}  // namespace sedem::io
