// The HDF5 C API as the checkpoint uses it: closing handles, typed datasets (chunked, Fletcher-32) with `unit` and
// `description` attributes, string datasets, and a reader that names the file and the dataset in every error.
#pragma once
#include <hdf5.h>

#include <cstdint>
#include <functional>
#include <string>
#include <type_traits>
#include <vector>

namespace sedem::io::hdf5 {

template <class T>
hid_t native_type() {
  if constexpr (std::is_same_v<T, double>)
    return H5T_NATIVE_DOUBLE;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return H5T_NATIVE_INT64;
  else if constexpr (std::is_same_v<T, std::uint64_t>)
    return H5T_NATIVE_UINT64;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return H5T_NATIVE_INT32;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return H5T_NATIVE_UINT32;
  else
    return H5T_NATIVE_UINT8;
}

// An HDF5 handle closed by the given function when it goes out of scope.
class Handle {
 public:
  Handle(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  operator hid_t() const { return id_; }
  bool ok() const { return id_ >= 0; }
  hid_t release() {  // the caller closes it (and checks the result)
    const hid_t id = id_;
    id_ = -1;
    return id;
  }

 private:
  hid_t id_;
  herr_t (*close_)(hid_t);
};

// What a dataset holds, for its attributes: unit ("1" dimensionless, "text" for strings) and meaning.
struct Meta {
  const char* unit;
  const char* description;
};

// Writes datasets into an open file; RuntimeError naming the dataset on any failure.
class Writer {
 public:
  explicit Writer(hid_t file) : file_(file) {}

  void group(const std::string& name, const char* description);
  template <class T>
  void vector(const std::string& name, const std::vector<T>& v, Meta meta) {
    write(name, native_type<T>(), v.size(), v.data(), meta);
  }
  // A dataset of n values that are not in one array: fill(begin, count, out) writes values [begin, begin + count)
  // to out, one chunk at a time (no copy of the whole dataset in memory).
  template <class T, class Fill>
  void pieces(const std::string& name, std::size_t n, Fill&& fill, Meta meta) {
    std::vector<T> buffer(chunk_length(sizeof(T), n));
    write_pieces(
        name, native_type<T>(), n, buffer.size(),
        [&](std::size_t begin, std::size_t count) -> const void* {
          fill(begin, count, buffer.data());
          return buffer.data();
        },
        meta);
  }
  template <class T>
  void scalar(const std::string& name, T value, Meta meta) {  // one value (a dataset of one, for its checksum)
    write(name, native_type<T>(), 1, &value, meta);
  }
  // A string dataset of one fixed-length string (h5dump prints it as text).
  void text(const std::string& name, const std::string& s, Meta meta);
  // A dataset of fixed-length strings, one per entry.
  void texts(const std::string& name, const std::vector<std::string>& s, Meta meta);
  // An attribute of an existing group or dataset ("/" is the file's root group): a string, or one double.
  void attribute(const std::string& object, const char* key, const std::string& text);
  void attribute(const std::string& object, const char* key, double value);
  // Data without attributes: the layout of formats 2 and 3 (tests write such files).
  void bare(const std::string& name, hid_t type, std::size_t n, const void* data);

 private:
  void write(const std::string& name, hid_t type, std::size_t n, const void* data, Meta meta);
  void write_pieces(const std::string& name, hid_t type, std::size_t n, std::size_t piece,
                    const std::function<const void*(std::size_t, std::size_t)>& fill, Meta meta);
  static std::size_t chunk_length(std::size_t element_size, std::size_t n);  // a dataset's chunk [elements]
  hid_t create(const std::string& name, hid_t type, std::size_t n);
  hid_t file_;
};

// Reads datasets of an open file; RuntimeError "checkpoint FILE: dataset NAME: ..." on any failure.
class Reader {
 public:
  Reader(hid_t file, std::string path) : file_(file), path_(std::move(path)) {}

  template <class T>
  std::vector<T> vector(const std::string& name) const {
    std::vector<T> v(count(name));
    read(name, native_type<T>(), v.data(), v.size());
    return v;
  }
  template <class T>
  T scalar(const std::string& name) const {
    const auto v = vector<T>(name);
    if (v.size() != 1) fail(name, "expected one value");
    return v[0];
  }
  std::string bytes_as_text(const std::string& name) const {  // formats 2 and 3: a string as uint8 values
    const auto v = vector<std::uint8_t>(name);
    return {v.begin(), v.end()};
  }
  std::vector<std::string> texts(const std::string& name) const;  // a dataset of fixed-length strings
  std::string text(const std::string& name) const;                // exactly one string
  bool exists(const std::string& name) const;
  [[noreturn]] void fail(const std::string& name, const std::string& what) const;
  const std::string& path() const { return path_; }

 private:
  std::size_t count(const std::string& name) const;
  void read(const std::string& name, hid_t type, void* data, std::size_t n) const;
  hid_t file_;
  std::string path_;
};

}  // namespace sedem::io::hdf5
