// DLVO adhesion helper against the reference numbers of PHYSICS.md §5 (seed values, c = 1e-4 -> 1e-1 mol/L).
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "physics/dlvo.hpp"

namespace sedem::physics {
namespace {

DlvoParams seed(double salt, const std::string& form) {
  DlvoParams p;  // A = 1e-20 J, H0 = 0.4 nm, z = 2, psi0 = 25 mV, T = 293 K, eps = 80 are the defaults
  p.salt_concentration = salt;
  p.form = form;
  return p;
}

// §5 gives two significant digits, so each value must round to them: |K - ref| <= half a unit in the last digit.
TEST(Dlvo, LiteralEquation4MatchesPhysicsReference) {
  EXPECT_NEAR(dlvo_adhesion(seed(1e-4, "literal")), 0.010, 0.5e-3);
  EXPECT_NEAR(dlvo_adhesion(seed(1e-1, "literal")), 0.0059, 0.5e-4);
}

TEST(Dlvo, ConsistentFormMatchesPhysicsReference) {
  EXPECT_NEAR(dlvo_adhesion(seed(1e-4, "consistent")), 0.0051, 0.5e-4);
  EXPECT_NEAR(dlvo_adhesion(seed(1e-1, "consistent")), 0.0031, 0.5e-4);
}

// At c -> 0 the double layer vanishes (n/kappa ~ sqrt(c): ~3e-8 relative at 1e-16 mol/L), leaving the van der Waals
// terms A/(12 H0^2) and A/(6 H0^2).
TEST(Dlvo, DiluteLimitIsVanDerWaals) {
  const double vdw = 1e-20 / (12 * 4e-10 * 4e-10);
  EXPECT_NEAR(dlvo_adhesion(seed(1e-16, "consistent")), vdw, 1e-6 * vdw);
  EXPECT_NEAR(dlvo_adhesion(seed(1e-16, "literal")), 2 * vdw, 1e-6 * vdw);
}

// Debye length of a 1e-3 mol/L 2:2 electrolyte in water at 293 K: 1/kappa = 4.81 nm (kappa^2 = 2 n z^2 e^2/(eps eps0
// kT)).
TEST(Dlvo, DebyeLength) { EXPECT_NEAR(1 / debye_kappa(seed(1e-3, "consistent")), 4.8135e-9, 1e-12); }

TEST(Dlvo, AdhesionFallsWithSaltByLessThanTwofold) {
  for (const std::string form : {"consistent", "literal"}) {
    double previous = dlvo_adhesion(seed(1e-4, form));
    for (const double c : {3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1}) {
      const double k = dlvo_adhesion(seed(c, form));
      EXPECT_LT(k, previous) << form << " at c = " << c;
      previous = k;
    }
    EXPECT_GT(previous, 0.5 * dlvo_adhesion(seed(1e-4, form))) << form;
  }
}

TEST(Dlvo, ReportNamesBothFormsAndTheSelectedValue) {
  const std::string r = dlvo_report(seed(1e-1, "literal"));
  EXPECT_NE(r.find("consistent = 0.003052 N/m"), std::string::npos) << r;
  EXPECT_NE(r.find("literal eq. (4) = 0.005876 N/m"), std::string::npos) << r;
  EXPECT_NE(r.find("Debye length"), std::string::npos) << r;
}

}  // namespace
}  // namespace sedem::physics
