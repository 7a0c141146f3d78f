// Typed and string datasets with their unit and description attributes, and their reader (HDF5 C API).
#include "io/hdf5_file.hpp"

#include <algorithm>
#include <cstring>

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::io::hdf5 {
namespace {

[[noreturn]] void cannot_write(const std::string& name) {
  throw RuntimeError(fmt::format("HDF5: cannot write {}", name));
}

// A fixed-length, NUL-padded C string type of `size` bytes (at least 1).
hid_t string_type(std::size_t size) {
  const hid_t t = H5Tcopy(H5T_C_S1);
  if (t < 0 || H5Tset_size(t, std::max<std::size_t>(1, size)) < 0 || H5Tset_strpad(t, H5T_STR_NULLPAD) < 0 ||
      H5Tset_cset(t, H5T_CSET_UTF8) < 0)
    throw RuntimeError("checkpoint: cannot make an HDF5 string type");
  return t;
}

void string_attribute(hid_t object, const char* name, const char* value, const std::string& owner) {
  Handle type(string_type(std::strlen(value)), H5Tclose);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  Handle attr(H5Acreate2(object, name, type, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr, type, value) < 0) cannot_write(owner + " (attribute " + name + ")");
}

}  // namespace

void Writer::group(const std::string& name, const char* description) {
  Handle g(H5Gcreate2(file_, name.c_str(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose);
  if (!g.ok()) cannot_write(name);
  if (description) string_attribute(g, "description", description, name);
}

hid_t Writer::create(const std::string& name, hid_t type, std::size_t count) {
  const hsize_t n = count;
  Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose);
  Handle props(H5Pcreate(H5P_DATASET_CREATE), H5Pclose), access(H5Pcreate(H5P_DATASET_ACCESS), H5Pclose);
  if (n > 0) {
    // Chunks of at most 64 KiB, written through (no chunk cache): the checksum filter copies one chunk at a time,
    // so writing a checkpoint costs a fixed few hundred KiB of memory, not a copy of each array.
    const hsize_t chunk = chunk_length(H5Tget_size(type), count);
    if (H5Pset_chunk(props, 1, &chunk) < 0 || H5Pset_fletcher32(props) < 0 ||
        H5Pset_chunk_cache(access, H5D_CHUNK_CACHE_NSLOTS_DEFAULT, 0, H5D_CHUNK_CACHE_W0_DEFAULT) < 0)
      cannot_write(name);
  }
  const hid_t set = H5Dcreate2(file_, name.c_str(), type, space, H5P_DEFAULT, props, access);
  if (set < 0) cannot_write(name);
  return set;
}

std::size_t Writer::chunk_length(std::size_t element_size, std::size_t n) {
  return std::min<std::size_t>(n, std::max<std::size_t>(1, (std::size_t{1} << 16) / element_size));
}

void Writer::write_pieces(const std::string& name, hid_t type, std::size_t n, std::size_t piece,
                          const std::function<const void*(std::size_t, std::size_t)>& fill, Meta meta) {
  Handle set(create(name, type, n), H5Dclose);
  Handle file_space(H5Dget_space(set), H5Sclose);
  if (!file_space.ok()) cannot_write(name);
  for (std::size_t begin = 0; begin < n; begin += piece) {  // one chunk per write
    const hsize_t start = begin, count = std::min(piece, n - begin);
    Handle memory_space(H5Screate_simple(1, &count, nullptr), H5Sclose);
    if (!memory_space.ok() || H5Sselect_hyperslab(file_space, H5S_SELECT_SET, &start, nullptr, &count, nullptr) < 0 ||
        H5Dwrite(set, type, memory_space, file_space, H5P_DEFAULT, fill(begin, count)) < 0)
      cannot_write(name);
  }
  string_attribute(set, "unit", meta.unit, name);
  string_attribute(set, "description", meta.description, name);
}

void Writer::bare(const std::string& name, hid_t type, std::size_t n, const void* data) {
  Handle set(create(name, type, n), H5Dclose);
  if (n > 0 && H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) cannot_write(name);
}

void Writer::write(const std::string& name, hid_t type, std::size_t n, const void* data, Meta meta) {
  Handle set(create(name, type, n), H5Dclose);
  if (n > 0 && H5Dwrite(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0) cannot_write(name);
  string_attribute(set, "unit", meta.unit, name);
  string_attribute(set, "description", meta.description, name);
}

void Writer::attribute(const std::string& object, const char* key, const std::string& text) {
  Handle o(H5Oopen(file_, object.c_str(), H5P_DEFAULT), H5Oclose);
  if (!o.ok()) cannot_write(object);
  string_attribute(o, key, text.c_str(), object);
}

void Writer::attribute(const std::string& object, const char* key, double value) {
  Handle o(H5Oopen(file_, object.c_str(), H5P_DEFAULT), H5Oclose);
  Handle space(H5Screate(H5S_SCALAR), H5Sclose);
  if (!o.ok() || !space.ok()) cannot_write(object);
  Handle attr(H5Acreate2(o, key, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT), H5Aclose);
  if (!attr.ok() || H5Awrite(attr, H5T_NATIVE_DOUBLE, &value) < 0) cannot_write(object + " (attribute " + key + ")");
}

void Writer::text(const std::string& name, const std::string& s, Meta meta) {
  Handle type(string_type(s.size()), H5Tclose);
  const std::string padded = s.empty() ? std::string(1, '\0') : s;
  write(name, type, 1, padded.data(), meta);
}

void Writer::texts(const std::string& name, const std::vector<std::string>& s, Meta meta) {
  std::size_t width = 1;
  for (const auto& t : s) width = std::max(width, t.size());
  std::string packed(width * s.size(), '\0');
  for (std::size_t k = 0; k < s.size(); ++k) std::copy(s[k].begin(), s[k].end(), packed.begin() + k * width);
  Handle type(string_type(width), H5Tclose);
  write(name, type, s.size(), packed.data(), meta);
}

void Reader::fail(const std::string& name, const std::string& what) const {
  throw RuntimeError(fmt::format("checkpoint {}: dataset {}: {}", path_, name, what));
}

bool Reader::exists(const std::string& name) const { return H5Lexists(file_, name.c_str(), H5P_DEFAULT) > 0; }

std::size_t Reader::count(const std::string& name) const {
  Handle set(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.ok()) fail(name, "missing");
  Handle space(H5Dget_space(set), H5Sclose);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  if (n < 0) fail(name, "unreadable");
  return static_cast<std::size_t>(n);
}

void Reader::read(const std::string& name, hid_t type, void* data, std::size_t n) const {
  Handle set(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
  if (!set.ok()) fail(name, "missing");
  if (n > 0 && H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data) < 0)
    fail(name, "checksum mismatch or unreadable data (the file is corrupted)");
}

std::vector<std::string> Reader::texts(const std::string& name) const {
  const std::size_t n = count(name);
  Handle set(H5Dopen2(file_, name.c_str(), H5P_DEFAULT), H5Dclose);
  Handle stored(H5Dget_type(set), H5Tclose);
  if (!stored.ok() || H5Tget_class(stored) != H5T_STRING || H5Tis_variable_str(stored) > 0)
    fail(name, "expected fixed-length strings");
  const std::size_t width = H5Tget_size(stored);
  Handle type(string_type(width), H5Tclose);
  std::string packed(width * n, '\0');
  read(name, type, packed.data(), n);
  std::vector<std::string> out;
  for (std::size_t k = 0; k < n; ++k) {
    const std::string_view cell(packed.data() + k * width, width);
    out.emplace_back(cell.substr(0, cell.find('\0')));
  }
  return out;
}

std::string Reader::text(const std::string& name) const {
  auto v = texts(name);
  if (v.size() != 1) fail(name, "expected one string");
  return std::move(v[0]);
}

}  // namespace sedem::io::hdf5
