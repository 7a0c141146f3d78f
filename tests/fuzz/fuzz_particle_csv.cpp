// libFuzzer target: the input bytes are an insertion CSV for io::read_particle_csv. It takes a path, so each input is
// written to this process's temporary file, unlinked as soon as it is created (nothing is left behind by a crash) and
// read through /proc/self/fd/N. Reading must return or throw InputError; any other exception, a crash or a sanitizer
// report is a finding, and so is a result that breaks the documented contract (csv.hpp): at least one row, equal
// column lengths, finite coordinates, radius > 0, species >= 0 (all 0 without the column).
#include <fcntl.h>
#include <unistd.h>

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>

#include "core/error.hpp"
#include "io/csv.hpp"

namespace {

namespace fs = std::filesystem;

[[noreturn]] void finding(const std::string& what) {
  std::fprintf(stderr, "fuzz_particle_csv: %s\n", what.c_str());
  std::abort();
}

int temp_fd() {
  static const int fd = [] {
    std::string name = (fs::temp_directory_path() / "sedem_fuzz_csv_XXXXXX").string();
    const int f = ::mkstemp(name.data());
    if (f < 0 || ::unlink(name.c_str()) != 0) finding("cannot create a temporary file in " + name);
    return f;
  }();
  return fd;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const int fd = temp_fd();
  if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, data, size, 0) != static_cast<ssize_t>(size))
    finding("cannot write the temporary file");
  static const fs::path path = "/proc/self/fd/" + std::to_string(fd);
  sedem::io::ParticleCsv csv;
  try {
    csv = sedem::io::read_particle_csv(path);
  } catch (const sedem::InputError&) {
    return 0;  // the expected way to reject input
  } catch (const std::exception& e) {
    finding(std::string("read_particle_csv threw an exception other than InputError: ") + e.what());
  }
  const std::size_t n = csv.size();
  if (n == 0) finding("returned no rows");
  if (csv.y.size() != n || csv.z.size() != n || csv.radius.size() != n || csv.species.size() != n)
    finding("columns of different lengths");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(csv.x[i]) || !std::isfinite(csv.y[i]) || !std::isfinite(csv.z[i]))
      finding("non-finite coordinate in row " + std::to_string(i));
    if (!(csv.radius[i] > 0) || !std::isfinite(csv.radius[i])) finding("bad radius in row " + std::to_string(i));
    if (csv.species[i] < 0 || (!csv.has_species && csv.species[i] != 0))
      finding("bad species in row " + std::to_string(i));
  }
  return 0;
}
