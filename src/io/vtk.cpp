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

}  // namespace

void write_vtp(const std::filesystem::path& path, const Particles& p, const std::vector<PointArray>& extra) {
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

  std::vector<std::string> lines;
  std::uint64_t appended_bytes = 0;
  for (const auto& b : blocks) {
    lines.push_back(
        fmt::format(R"(        <DataArray type="{}" Name="{}" NumberOfComponents="{}" format="appended" offset="{}"/>)",
                    b.type, xml_escaped(b.name), b.components, appended_bytes));
    appended_bytes += sizeof(std::uint64_t) + b.bytes;
  }
  const auto point_data = std::span(lines).first(point_data_count);
  const std::string head = fmt::format(
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" header_type=\"UInt64\">\n"
      "  <PolyData>\n"
      "    <Piece NumberOfPoints=\"{0}\" NumberOfVerts=\"{0}\" NumberOfLines=\"0\" NumberOfStrips=\"0\" "
      "NumberOfPolys=\"0\">\n"
      "      <PointData Scalars=\"radius\" Vectors=\"velocity\">\n{1}\n"
      "      </PointData>\n"
      "      <Points>\n{2}\n      </Points>\n"
      "      <Verts>\n{3}\n{4}\n      </Verts>\n"
      "    </Piece>\n"
      "  </PolyData>\n"
      "  <AppendedData encoding=\"raw\">\n   _",
      n, fmt::join(point_data, "\n"), lines[point_data_count], lines[point_data_count + 1],
      lines[point_data_count + 2]);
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

void PvdSeries::write() const {
  std::string out =
      "<?xml version=\"1.0\"?>\n"
      "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (const auto& [time, file] : entries_)
    out += fmt::format("    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{}\"/>\n", time, xml_escaped(file));
  out += "  </Collection>\n</VTKFile>\n";
  write_file_atomic(pvd_path_, out);
}

}  // namespace sedem::io
