// The unit and meaning of each array of the field lists (Particles::for_each_field, ContactHistory::for_each_field)
// as the checkpoint writes them: the one place besides the lists that knows their names (ARCHITECTURE rule 3).
#pragma once
#include <string_view>

#include "io/hdf5_file.hpp"

namespace sedem::io {

// RuntimeError for a field without an entry: a new field cannot be checkpointed without its unit.
hdf5::Meta particle_field_meta(std::string_view name);
hdf5::Meta history_field_meta(std::string_view name);

}  // namespace sedem::io
