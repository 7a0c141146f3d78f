// The continuous feed ([feed]): suspension entering through the top of the box at a volume rate (or at the piston's
// filtrate rate), its particles drawn from the scenario's species and placed without overlap in an entry layer.
#pragma once
#include <cstdint>
#include <vector>

#include "integrate/system.hpp"
#include "scenario/scenario.hpp"

namespace sedem::app {

// Where a feed stands (checkpointed with the run's progress).
struct FeedProgress {
  std::int64_t fed = 0;  // particles added so far
  double owed = 0;       // solids volume due and not yet placed [m^3]
  double volume = 0;     // solids volume added so far [m^3]
};

class Feed {
 public:
  // Inactive unless the scenario has [feed] rate > 0 or filtration = true.
  Feed(const Scenario& s, FeedProgress at);
  bool active() const { return active_; }
  const FeedProgress& progress() const { return at_; }

  // After a step of length dt: the solids volume C_f Q dt falls due (Q = S |v_p| for a fed filter), and the particles
  // it pays for are placed and added to `sys`. Deterministic: particle k is drawn from its own random stream of the
  // run's seed. Throws RuntimeError when the entry layer has no room for long (the rate is too high for it).
  void after_step(System& sys, double dt);

 private:
  struct Drawn {
    double radius;
    std::int32_t species;
    double x, y, z;
  };
  Drawn draw(std::int64_t k, const System& sys, bool& placed) const;

  Scenario s_;
  bool active_ = false;
  FeedProgress at_;
  std::vector<double> species_weight_;  // cumulative probability of each species per particle
  std::vector<Scenario> single_;        // per species: the scenario with count = 1 (one draw of its distribution)
};

}  // namespace sedem::app
