// The snapshot series as one H5Part file (snapshots.h5part), the layout ParaView's H5Part reader opens: a group
// /Step#<k> per snapshot with a TimeValue attribute [s] and 1-D datasets x, y, z and one per point array.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "io/hdf5_file.hpp"
#include "io/vtk.hpp"

namespace sedem::io {

// A point array of the snapshot with its unit and meaning (the attributes of its datasets).
struct StepArray {
  const PointArray* array;
  hdf5::Meta meta;
};

// One step, written atomically into its own file `path` as the group /Step#<step>: TimeValue (the snapshot's time
// [s]) and TimeValue_unit attributes; datasets x, y, z [m], id, species, radius [m], velocity_0..2 [m/s] and each
// extra array (a 1-component array under its name, an n-component one as name_0 .. name_<n-1>, which ParaView's
// reader joins into one vector again), each with `unit` and `description` attributes.
void write_h5part_step(const std::filesystem::path& path, std::int64_t step, double time, const Particles& p,
                       const std::vector<StepArray>& extra);

// The series: the step files, in order (file k holds /Step#k), copied into one file written atomically at `path`,
// with the root attribute `description` and the dataset /species_names (the name of each species index). Throws
// RuntimeError naming a missing or unreadable step file.
void write_h5part_series(const std::filesystem::path& path, const std::vector<std::filesystem::path>& steps,
                         const std::vector<std::string>& species_names);

// Whether the series file at `series` holds /Step#<step>; if so, copies it into a step file written atomically at
// `path` (a resumed run takes back the steps of a finished series before it extends it).
bool extract_h5part_step(const std::filesystem::path& series, std::int64_t step, const std::filesystem::path& path);

// The group name of step k: "Step#k".
std::string h5part_step_name(std::int64_t step);

}  // namespace sedem::io
