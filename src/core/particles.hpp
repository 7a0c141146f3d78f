// Particle storage: structure of arrays indexed by local slot i; id is the stable tag. `for_each_field` is the one
// list of its arrays: checkpoints, restore, MPI migration and the ghost exchanges iterate it.
#pragma once
#include <cstddef>
#include <cstdint>
#include <vector>

namespace sedem {

struct Particles {
  std::vector<double> x, y, z;       // position [m]
  std::vector<double> vx, vy, vz;    // velocity [m/s]
  std::vector<double> fx, fy, fz;    // total force [N]
  std::vector<double> radius, mass;  // [m], [kg]
  std::vector<double> inv_mass;      // [1/kg]
  std::vector<std::int64_t> id;
  std::vector<std::int32_t> species;
  std::vector<double> x_built, y_built, z_built;  // position at the last pair-list build [m] (engine only)
  std::vector<double> wx, wy, wz;                 // angular velocity omega [rad/s] (rotating runs only)
  std::vector<double> tqx, tqy, tqz;              // total torque [N m] (rotating runs only)

  // What a field is to the engine (bit flags of for_each_field).
  enum Role : unsigned {
    kEvolving = 1,  // changes during a run: a checkpoint saves it and restore copies it
    kSaved = 2,     // written to checkpoints (derived fields, like the mass, follow from the scenario)
    kGhost = 4,     // copied to the ghosts of another process at a list build
    kMoving = 8,    // refreshed on the ghosts at every step between list builds
    kRotation = 16,  // present only in rotating runs (contact.rotation): empty otherwise, and absent from records
  };

  // Calls f(name, member pointer, roles) for every array, in a fixed order. Every array migrates with its particle.
  template <class F>
  static void for_each_field(F&& f) {
    f("x", &Particles::x, kEvolving | kSaved | kGhost | kMoving);
    f("y", &Particles::y, kEvolving | kSaved | kGhost | kMoving);
    f("z", &Particles::z, kEvolving | kSaved | kGhost | kMoving);
    f("vx", &Particles::vx, kEvolving | kSaved | kGhost | kMoving);
    f("vy", &Particles::vy, kEvolving | kSaved | kGhost | kMoving);
    f("vz", &Particles::vz, kEvolving | kSaved | kGhost | kMoving);
    f("fx", &Particles::fx, kEvolving | kSaved);
    f("fy", &Particles::fy, kEvolving | kSaved);
    f("fz", &Particles::fz, kEvolving | kSaved);
    f("radius", &Particles::radius, kSaved | kGhost);
    f("mass", &Particles::mass, kGhost);
    f("inv_mass", &Particles::inv_mass, kGhost);
    f("id", &Particles::id, kSaved | kGhost);
    f("species", &Particles::species, kSaved | kGhost);
    f("x_built", &Particles::x_built, kEvolving | kSaved | kGhost);
    f("y_built", &Particles::y_built, kEvolving | kSaved | kGhost);
    f("z_built", &Particles::z_built, kEvolving | kSaved | kGhost);
    f("wx", &Particles::wx, kEvolving | kSaved | kGhost | kMoving | kRotation);
    f("wy", &Particles::wy, kEvolving | kSaved | kGhost | kMoving | kRotation);
    f("wz", &Particles::wz, kEvolving | kSaved | kGhost | kMoving | kRotation);
    f("tqx", &Particles::tqx, kEvolving | kSaved | kRotation);
    f("tqy", &Particles::tqy, kEvolving | kSaved | kRotation);
    f("tqz", &Particles::tqz, kEvolving | kSaved | kRotation);
  }
  // Whether a field of these roles is held in a run that rotates (`rotation`) or not.
  static bool present(unsigned roles, bool rotation) { return rotation || !(roles & kRotation); }

  std::size_t size() const { return x.size(); }

  // n particles, every field zero; the rotation fields are empty unless `rotation`.
  void resize(std::size_t n, bool rotation = false) {
    for_each_field([&](const char*, auto field, unsigned roles) {
      (this->*field).assign(present(roles, rotation) ? n : 0, {});
    });
  }
  // The rotation fields kept (zero where they were absent) or gone, the others untouched.
  void set_rotation(bool rotation) {
    const std::size_t n = size();
    for_each_field([&](const char*, auto field, unsigned roles) {
      auto& v = this->*field;
      if (!(roles & kRotation)) return;
      if (!rotation)
        v.clear();
      else if (v.size() != n)
        v.assign(n, {});
    });
  }
};

}  // namespace sedem
