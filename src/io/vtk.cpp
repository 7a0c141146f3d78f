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

// One appended array: its XML description, its size and its bytes: those of an array in memory, written from there
// (`data`), or made tuple by tuple (`fill` writes tuples [first, first + count) of `tuple_bytes` each at dst) into a
// small buffer that is written and reused, so that no copy of a whole array or file is ever held.
struct Block {
  std::string_view type;
  std::string name;
  int components = 1;
  std::uint64_t bytes = 0;
  const char* data = nullptr;
  std::size_t tuple_bytes = 0;
  std::function<void(char* dst, std::size_t first, std::size_t count)> fill;
  const StreamedArray* streamed = nullptr;  // or made value by value by a StreamedArray
};

Block streamed(const StreamedArray& a, std::size_t tuples, std::string name) {
  return {a.integers ? "Int64" : "Float64", std::move(name), a.components,
          tuples * static_cast<std::size_t>(a.components) * 8, nullptr, 0, {}, &a};
}

template <class T>
Block contiguous(std::string name, int components, std::span<const T> values) {
  return {vtk_type<T>(), std::move(name), components, values.size_bytes(),
          reinterpret_cast<const char*>(values.data()), 0, {}};
}

Block interleaved(std::string name, const std::vector<double>& a, const std::vector<double>& b,
                  const std::vector<double>& c) {
  return {"Float64", std::move(name), 3, 3 * sizeof(double) * a.size(), nullptr, 3 * sizeof(double),
          [&a, &b, &c](char* dst, std::size_t first, std::size_t count) {
            for (std::size_t i = first; i < first + count; ++i, dst += 3 * sizeof(double)) {
              const double xyz[3] = {a[i], b[i], c[i]};
              std::memcpy(dst, xyz, sizeof xyz);
            }
          }};
}

// Int64 values first, first + 1, ..., first + n - 1.
Block counting(std::string name, std::size_t n, std::int64_t first_value) {
  return {"Int64", std::move(name), 1, n * sizeof(std::int64_t), nullptr, sizeof(std::int64_t),
          [first_value](char* dst, std::size_t first, std::size_t count) {
            for (std::size_t i = first; i < first + count; ++i, dst += sizeof(std::int64_t)) {
              const std::int64_t v = first_value + static_cast<std::int64_t>(i);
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

// The head (everything up to the '_' of the appended data), then each block's byte count and bytes, then the tail,
// written piece by piece.
void write_appended(const std::filesystem::path& path, const std::string& head, const std::vector<Block>& blocks) {
  constexpr std::string_view tail = "\n  </AppendedData>\n</VTKFile>\n";
  constexpr std::size_t chunk_bytes = std::size_t{1} << 16;
  std::vector<char> chunk;
  write_file_atomic_pieces(path, [&](const std::function<void(std::string_view)>& emit) {
    emit(head);
    for (const auto& b : blocks) {
      emit(std::string_view(reinterpret_cast<const char*>(&b.bytes), sizeof b.bytes));
      if (b.streamed) {
        std::uint64_t made = 0;
        auto put_bytes = [&](const void* v) {
          const std::size_t at = chunk.size();
          chunk.resize(at + 8);
          std::memcpy(chunk.data() + at, v, 8);
          made += 8;
          if (chunk.size() >= chunk_bytes) {
            emit(std::string_view(chunk.data(), chunk.size()));
            chunk.clear();
          }
        };
        chunk.clear();
        chunk.reserve(chunk_bytes + 8);
        if (b.streamed->integers)
          b.streamed->produce_integers([&](std::int64_t v) { put_bytes(&v); });
        else
          b.streamed->produce([&](double v) { put_bytes(&v); });
        emit(std::string_view(chunk.data(), chunk.size()));
        if (made != b.bytes)
          throw RuntimeError(fmt::format("cannot write {}: array \"{}\" made {} bytes of its {}", path.string(),
                                         b.name, made, b.bytes));
        continue;
      }
      if (!b.fill) {  // an array in memory (possibly empty, with no data pointer)
        emit(std::string_view(b.data, b.bytes));
        continue;
      }
      const std::size_t tuples = b.bytes / b.tuple_bytes, per_chunk = std::max<std::size_t>(1, chunk_bytes / b.tuple_bytes);
      chunk.resize(per_chunk * b.tuple_bytes);
      for (std::size_t first = 0; first < tuples; first += per_chunk) {
        const std::size_t count = std::min(per_chunk, tuples - first);
        b.fill(chunk.data(), first, count);
        emit(std::string_view(chunk.data(), count * b.tuple_bytes));
      }
    }
    emit(tail);
  });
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
  write_appended(path, head, blocks);
}

namespace {

// The file of polylines or polygons: blocks hold the np point arrays, the nc cell arrays, then Points,
// connectivity and offsets.
void write_polydata(const std::filesystem::path& path, std::size_t points, std::size_t cells, bool polygons,
                    const std::vector<Block>& blocks, std::size_t np, std::size_t nc, const FieldData& field) {
  const Layout l = layout(blocks);
  const auto point_data = std::span(l.tags).first(np), cell_data = std::span(l.tags).subspan(np, nc);
  const char* cell_kind = polygons ? "Polys" : "Lines";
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
      kFileHead, field_data_xml(field), points, polygons ? 0 : cells, polygons ? cells : 0,
      fmt::join(point_data, "\n"), fmt::join(cell_data, "\n"), l.tags[np + nc], cell_kind, l.tags[np + nc + 1],
      l.tags[np + nc + 2]);
  write_appended(path, head, blocks);
}

}  // namespace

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
  write_polydata(path, points, cells, d.polygons, blocks, d.point_data.size(), d.cell_data.size(), field);
}

void write_vtp(const std::filesystem::path& path, const StreamedPolyData& d, const FieldData& field) {
  std::set<std::string> names;
  for (const auto& a : d.cell_data)
    if (a.name.empty() || a.components < 1 || !names.insert(a.name).second || !(a.integers ? !!a.produce_integers : !!a.produce))
      throw RuntimeError(
          fmt::format("cannot write {}: cell array \"{}\" has no name, one already used or no values", path.string(),
                      a.name));
  if (d.points_xyz.components != 3 || d.points_xyz.integers || d.connectivity.components != 1 ||
      !d.connectivity.integers || d.offsets.components != 1 || !d.offsets.integers)
    throw RuntimeError(fmt::format("cannot write {}: the points must be Float64 triples, the cells Int64", path.string()));
  std::vector<Block> blocks;
  for (const auto& a : d.cell_data) blocks.push_back(streamed(a, d.cells, a.name));
  blocks.push_back(streamed(d.points_xyz, d.points, "Points"));
  blocks.push_back(streamed(d.connectivity, d.connections, "connectivity"));
  blocks.push_back(streamed(d.offsets, d.cells, "offsets"));
  write_polydata(path, d.points, d.cells, d.polygons, blocks, 0, d.cell_data.size(), field);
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
