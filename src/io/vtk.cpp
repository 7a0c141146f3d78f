// VTK XML writers. Appended raw data: each array is a UInt64 byte count followed by its bytes; offsets in the
// XML count from the byte after the '_' that opens <AppendedData>.
#include "io/vtk.hpp"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cstdint>
#include <cstring>
#include <functional>
#include <memory>
#include <set>
#include <span>
#include <string_view>
#include <type_traits>

#include <fmt/format.h>
#include <fmt/ranges.h>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace sedem::io {
namespace {

static_assert(std::endian::native == std::endian::little, "VTK output is written as LittleEndian raw bytes");

std::string xml_escaped(std::string_view s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

template <class T>
constexpr std::string_view vtk_type() {
  if constexpr (std::is_same_v<T, double>) return "Float64";
  if constexpr (std::is_same_v<T, std::int32_t>) return "Int32";
  if constexpr (std::is_same_v<T, std::int64_t>) return "Int64";
}

// One appended array: its XML description, its size and how to copy its bytes into the output buffer. The output
// is allocated once and filled in place, because touching fresh memory dominates the cost at 1e6 particles.
struct Block {
  std::string_view type;
  std::string name;
  int components = 1;
  std::uint64_t bytes = 0;
  std::function<void(char*)> fill;
};

template <class T>
Block contiguous(std::string name, int components, std::span<const T> values) {
  return {vtk_type<T>(), std::move(name), components, values.size_bytes(),
          [values](char* dst) { std::memcpy(dst, values.data(), values.size_bytes()); }};
}

Block interleaved(std::string name, const std::vector<double>& a, const std::vector<double>& b,
                  const std::vector<double>& c) {
  return {"Float64", std::move(name), 3, 3 * sizeof(double) * a.size(), [&a, &b, &c](char* dst) {
            for (std::size_t i = 0; i < a.size(); ++i, dst += 3 * sizeof(double)) {
              const double xyz[3] = {a[i], b[i], c[i]};
              std::memcpy(dst, xyz, sizeof xyz);
            }
          }};
}

// Int64 values first, first + 1, ..., first + n - 1.
Block counting(std::string name, std::size_t n, std::int64_t first) {
  return {"Int64", std::move(name), 1, n * sizeof(std::int64_t), [n, first](char* dst) {
            for (std::size_t i = 0; i < n; ++i, dst += sizeof(std::int64_t)) {
              const std::int64_t v = first + static_cast<std::int64_t>(i);
              std::memcpy(dst, &v, sizeof v);
            }
          }};
}

void check_extra(const std::filesystem::path& path, std::size_t n, const std::vector<PointArray>& extra) {
  std::set<std::string> names{"radius", "species", "id", "velocity"};
  for (const auto& a : extra) {
    auto fail = [&](std::string_view why) {
      throw RuntimeError(fmt::format("cannot write {}: point array \"{}\" {}", path.string(), a.name, why));
    };
    if (a.name.empty()) fail("has no name");
    if (!names.insert(a.name).second) fail("has a name already used");
    if (a.components < 1) fail(fmt::format("has {} components", a.components));
    if (a.values.size() != n * static_cast<std::size_t>(a.components))
      fail(fmt::format("has {} values for {} points x {} components", a.values.size(), n, a.components));
  }
}

// <FieldData> inline in ascii: TIME at full precision, each string array as VTK writes them (the character codes of
// each string, each string ended by 0).
std::string field_data_xml(const FieldData& field) {
  std::string out = fmt::format(
      "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TIME\" NumberOfTuples=\"1\" format=\"ascii\">{:.17g}"
      "</DataArray>\n",
      field.time);
  for (const auto& [name, values] : field.strings) {
    std::vector<std::string> codes;
    for (const auto& v : values) {
      for (const unsigned char c : v) codes.push_back(std::to_string(static_cast<int>(c)));
      codes.emplace_back("0");
    }
    out += fmt::format(
        "      <DataArray type=\"String\" Name=\"{}\" NumberOfTuples=\"{}\" format=\"ascii\">{}</DataArray>\n",
        xml_escaped(name), values.size(), fmt::join(codes, " "));
  }
  return out + "    </FieldData>\n";
}

// The XML tag of each block, and their appended bytes after the head.
struct Layout {
  std::vector<std::string> tags;
  std::uint64_t appended_bytes = 0;
};
Layout layout(const std::vector<Block>& blocks) {
  Layout l;
  for (const auto& b : blocks) {
    l.tags.push_back(
        fmt::format(R"(        <DataArray type="{}" Name="{}" NumberOfComponents="{}" format="appended" offset="{}"/>)",
                    b.type, xml_escaped(b.name), b.components, l.appended_bytes));
    l.appended_bytes += sizeof(std::uint64_t) + b.bytes;
  }
  return l;
}

// The head (everything up to the '_' of the appended data), then each block's byte count and bytes, then the tail.
void write_appended(const std::filesystem::path& path, const std::string& head, const std::vector<Block>& blocks,
                    std::uint64_t appended_bytes) {
  constexpr std::string_view tail = "\n  </AppendedData>\n</VTKFile>\n";
  const std::size_t size = head.size() + appended_bytes + tail.size();
  const auto buffer = std::make_unique_for_overwrite<char[]>(size);
  char* dst = std::copy(head.begin(), head.end(), buffer.get());
  for (const auto& b : blocks) {
    std::memcpy(dst, &b.bytes, sizeof b.bytes);
    b.fill(dst + sizeof b.bytes);
    dst += sizeof b.bytes + b.bytes;
  }
  std::copy(tail.begin(), tail.end(), dst);
  write_file_atomic(path, std::string_view(buffer.get(), size));
}

constexpr std::string_view kFileHead =
    "<?xml version=\"1.0\"?>\n"
    "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
    "  <PolyData>\n";

}  // namespace

void write_vtp(const std::filesystem::path& path, const Particles& p, const std::vector<PointArray>& extra,
               const FieldData& field) {
  const std::size_t n = p.size();
  assert(p.y.size() == n && p.z.size() == n && p.vx.size() == n && p.vy.size() == n && p.vz.size() == n &&
         p.radius.size() == n && p.id.size() == n && p.species.size() == n);
  check_extra(path, n, extra);

  std::vector<Block> blocks;
  blocks.push_back(contiguous<double>("radius", 1, p.radius));
  blocks.push_back(contiguous<std::int32_t>("species", 1, p.species));
  blocks.push_back(contiguous<std::int64_t>("id", 1, p.id));
  blocks.push_back(interleaved("velocity", p.vx, p.vy, p.vz));
  for (const auto& a : extra) blocks.push_back(contiguous<double>(a.name, a.components, a.values));
  const std::size_t point_data_count = blocks.size();
  blocks.push_back(interleaved("Points", p.x, p.y, p.z));
  blocks.push_back(counting("connectivity", n, 0));
  blocks.push_back(counting("offsets", n, 1));

  const Layout l = layout(blocks);
  const auto point_data = std::span(l.tags).first(point_data_count);
  const std::string head = fmt::format(
      "{5}{6}"
      "    <Piece NumberOfPoints=\"{0}\" NumberOfVerts=\"{0}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"0\">\n"
      "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n{1}\n"
      "      </PointData>\n"
      "      <Points>\n{2}\n      </Points>\n"
      "      <Verts>\n{3}\n{4}\n      </Verts>\n"
      "    </Piece>\n"
      "  </PolyData>\n"
      "  <AppendedData encoding=\"raw\">\n   _",
      n, fmt::join(point_data, "\n"), l.tags[point_data_count], l.tags[point_data_count + 1],
      l.tags[point_data_count + 2], kFileHead, field_data_xml(field));
  write_appended(path, head, blocks, l.appended_bytes);
}

void write_vtp(const std::filesystem::path& path, const PolyData& d, const FieldData& field) {
  const std::size_t points = d.points.size() / 3, cells = d.offsets.size();
  auto fail = [&](const std::string& why) {
    throw RuntimeError(fmt::format("cannot write {}: {}", path.string(), why));
  };
  if (d.points.size() != 3 * points) fail("the point coordinates are not triples");
  if (!d.offsets.empty() && static_cast<std::size_t>(d.offsets.back()) != d.connectivity.size())
    fail("the last cell offset is not the end of the connectivity");
  for (const std::int64_t k : d.connectivity)
    if (k < 0 || static_cast<std::size_t>(k) >= points) fail(fmt::format("a cell names point {} of {}", k, points));
  std::set<std::string> names;
  auto check = [&](const DataArray& a, std::size_t count, const char* what) {
    const std::size_t size = a.values.empty() ? a.integers.size() : a.values.size();
    if (a.name.empty() || !names.insert(std::string(what) + a.name).second)
      fail(fmt::format("{} array \"{}\" has no name or one already used", what, a.name));
    if (a.components < 1 || size != count * static_cast<std::size_t>(a.components))
      fail(
          fmt::format("{} array \"{}\" has {} values for {} x {} components", what, a.name, size, count, a.components));
  };
  auto block = [](const DataArray& a) {
    return a.values.empty() && !a.integers.empty() ? contiguous<std::int64_t>(a.name, a.components, a.integers)
                                                   : contiguous<double>(a.name, a.components, a.values);
  };
  std::vector<Block> blocks;
  for (const auto& a : d.point_data) check(a, points, "point"), blocks.push_back(block(a));
  for (const auto& a : d.cell_data) check(a, cells, "cell"), blocks.push_back(block(a));
  blocks.push_back(contiguous<double>("Points", 3, d.points));
  blocks.push_back(contiguous<std::int64_t>("connectivity", 1, d.connectivity));
  blocks.push_back(contiguous<std::int64_t>("offsets", 1, d.offsets));

  const Layout l = layout(blocks);
  const std::size_t np = d.point_data.size(), nc = d.cell_data.size();
  const auto point_data = std::span(l.tags).first(np), cell_data = std::span(l.tags).subspan(np, nc);
  const char* cell_kind = d.polygons ? "Polys" : "Lines";
  const std::string head = fmt::format(
      "{0}{1}"
      "    <Piece NumberOfPoints=\"{2}\" NumberOfVerts=\"0\" NumberOfLines=\"{3}\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"{4}\">\n"
      "      <PointData>\n{5}\n      </PointData>\n"
      "      <CellData>\n{6}\n      </CellData>\n"
      "      <Points>\n{7}\n      </Points>\n"
      "      <{8}>\n{9}\n{10}\n      </{8}>\n"
      "    </Piece>\n"
      "  </PolyData>\n"
      "  <AppendedData encoding=\"raw\">\n   _",
      kFileHead, field_data_xml(field), points, d.polygons ? 0 : cells, d.polygons ? cells : 0,
      fmt::join(point_data, "\n"), fmt::join(cell_data, "\n"), l.tags[np + nc], cell_kind, l.tags[np + nc + 1],
      l.tags[np + nc + 2]);
  write_appended(path, head, blocks, l.appended_bytes);
}

void PvdSeries::write() const {
  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const auto& [time, file, part] : entries_)
    out += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"{}\" file=\"{}\"/>\n", time, part,
                       xml_escaped(file));
  out += "  </Collection>\n</VTKFile>\n";
  write_file_atomic(pvd_path_, out);
}

}  // namespace sedem::io
