// Units and descriptions of the checkpointed particle and contact-history fields, by their field-list names.
#include "io/checkpoint_fields.hpp"

#include <fmt/format.h>

#include "core/error.hpp"

namespace sedem::io {

hdf5::Meta particle_field_meta(std::string_view name) {
  if (name == "x" || name == "y" || name == "z") return {"m", "particle centre"};
  if (name == "vx" || name == "vy" || name == "vz") return {"m/s", "particle velocity (half-step at a checkpoint)"};
  if (name == "fx" || name == "fy" || name == "fz") return {"N", "total force on the particle"};
  if (name == "radius") return {"m", "particle radius"};
  if (name == "id") return {"1", "stable particle tag"};
  if (name == "species") return {"1", "species index ([[species]] order)"};
  if (name == "x_built" || name == "y_built" || name == "z_built")
    return {"m", "particle centre at the last pair-list build"};
  if (name == "wx" || name == "wy" || name == "wz")
    return {"rad/s", "angular velocity omega (half-step at a checkpoint; rotating runs)"};
  if (name == "tqx" || name == "tqy" || name == "tqz") return {"N m", "total torque on the particle (rotating runs)"};
  throw RuntimeError(fmt::format("checkpoint: particle field {} has no unit (io/checkpoint_fields.cpp)", name));
}

hdf5::Meta history_field_meta(std::string_view name) {
  if (name == "unloading") return {"1", "hysteresis branch per contact entry: 0 = loading, 1 = unloading"};
  if (name == "xi_x" || name == "xi_y" || name == "xi_z")
    return {"m", "tangential spring per contact entry (empty on a plane without friction)"};
  if (name == "roll_x" || name == "roll_y" || name == "roll_z")
    return {"rad", "rolling spring per contact entry (rotating runs; empty on a plane without friction)"};
  if (name == "twist") return {"rad", "twisting spring per contact entry (rotating runs; empty on a plane without friction)"};
  throw RuntimeError(fmt::format("checkpoint: history field {} has no unit (io/checkpoint_fields.cpp)", name));
}

}  // namespace sedem::io
