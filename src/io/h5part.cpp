// H5Part output: each snapshot a step file of its own (written atomically, so a killed run leaves whole steps), and
// at the end of the run the series assembled from them into one file by H5Ocopy (also atomically).
#include "io/h5part.hpp"

#include <fmt/format.h>

#include "core/error.hpp"
#include "io/atomic_file.hpp"

namespace sedem::io {
namespace fs = std::filesystem;
namespace {

using hdf5::Handle;

// A new HDF5 file at tmp (the temporary name of write_file_atomic_by), in the oldest file format that holds it, so
// that every HDF5 >= 1.8 reader (ParaView's H5Part reader, h5py) opens it.
hid_t create_file(const fs::path& tmp) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_EXCL, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) throw RuntimeError(fmt::format("H5Part: cannot create {}", tmp.string()));
  return file;
}

void close_file(Handle& file, const fs::path& tmp) {
  if (H5Fclose(file.release()) < 0) throw RuntimeError(fmt::format("H5Part: cannot write {}", tmp.string()));
  H5garbage_collect();  // HDF5's free lists back to the heap (see write_checkpoint)
}

// The components of an n-component array: `name` alone, or name_0 .. name_<n-1>.
std::string component_name(const std::string& name, int components, int k) {
  return components == 1 ? name : fmt::format("{}_{}", name, k);
}

}  // namespace

std::string h5part_step_name(std::int64_t step) { return fmt::format("Step#{}", step); }

void write_h5part_step(const fs::path& path, std::int64_t step, double time, const Particles& p,
                       const std::vector<StepArray>& extra) {
  const std::size_t n = p.size();
  const std::string g = h5part_step_name(step);
  write_file_atomic_by(path, [&](const fs::path& tmp) {
    Handle file(create_file(tmp), H5Fclose);
    hdf5::Writer w(file);
    w.group(g, "one snapshot of the particles (H5Part step)");
    w.attribute(g, "TimeValue", time);
    w.attribute(g, "TimeValue_unit", std::string("s"));
    w.vector(g + "/x", p.x, {"m", "position x"});
    w.vector(g + "/y", p.y, {"m", "position y"});
    w.vector(g + "/z", p.z, {"m", "position z (up)"});
    w.vector(g + "/id", p.id, {"1", "stable particle id"});
    w.vector(g + "/species", p.species, {"1", "species index (/species_names)"});
    w.vector(g + "/radius", p.radius, {"m", "radius"});
    w.vector(g + "/velocity_0", p.vx, {"m/s", "velocity x"});
    w.vector(g + "/velocity_1", p.vy, {"m/s", "velocity y"});
    w.vector(g + "/velocity_2", p.vz, {"m/s", "velocity z"});
    std::vector<double> column(n);
    for (const StepArray& e : extra) {
      const PointArray& a = *e.array;
      const auto c = static_cast<std::size_t>(a.components);
      if (a.values.size() != n * c)
        throw RuntimeError(fmt::format("cannot write {}: point array \"{}\" has {} values for {} points x {}",
                                       path.string(), a.name, a.values.size(), n, c));
      for (std::size_t k = 0; k < c; ++k) {
        for (std::size_t i = 0; i < n; ++i) column[i] = a.values[i * c + k];
        const std::string description =
            c == 1 ? e.meta.description : fmt::format("{} (component {} of {})", e.meta.description, k, c);
        w.vector(g + "/" + component_name(a.name, a.components, static_cast<int>(k)), column,
                 {e.meta.unit, description.c_str()});
      }
    }
    close_file(file, tmp);
  });
}

void write_h5part_series(const fs::path& path, const std::vector<fs::path>& steps,
                         const std::vector<std::string>& species_names) {
  write_file_atomic_by(path, [&](const fs::path& tmp) {
    Handle file(create_file(tmp), H5Fclose);
    hdf5::Writer w(file);
    w.attribute("/", "description",
                std::string("sedem snapshot series (H5Part: /Step#<k> per snapshot, attribute TimeValue [s]; every "
                            "dataset has unit and description attributes)"));
    w.texts("species_names", species_names, {"text", "the name of each species index"});
    for (std::size_t k = 0; k < steps.size(); ++k) {
      const std::string g = h5part_step_name(static_cast<std::int64_t>(k));
      Handle step(H5Fopen(steps[k].c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
      if (!step.ok())
        throw RuntimeError(fmt::format("H5Part: cannot read step {} of the series from {}", k, steps[k].string()));
      if (H5Ocopy(step, g.c_str(), file, g.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
        throw RuntimeError(fmt::format("H5Part: {} holds no group {}", steps[k].string(), g));
    }
    close_file(file, tmp);
  });
}

bool extract_h5part_step(const fs::path& series, std::int64_t step, const fs::path& path) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (!fs::is_regular_file(series)) return false;
  Handle from(H5Fopen(series.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose);
  const std::string g = h5part_step_name(step);
  if (!from.ok() || H5Lexists(from, g.c_str(), H5P_DEFAULT) <= 0) return false;
  write_file_atomic_by(path, [&](const fs::path& tmp) {
    Handle file(create_file(tmp), H5Fclose);
    if (H5Ocopy(from, g.c_str(), file, g.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
      throw RuntimeError(fmt::format("H5Part: cannot copy {} of {}", g, series.string()));
    close_file(file, tmp);
  });
  return true;
}

}  // namespace sedem::io
