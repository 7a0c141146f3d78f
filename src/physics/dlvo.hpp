// DLVO estimate of the adhesion coefficient K_ad from colloid parameters (PHYSICS.md §5, seed paper eq. 4).
// Information route only: the engine reads Material::adhesion; the loader fills it from here when [material.dlvo] is
// given. The parameter struct lives here: physics includes nothing from scenario/, io/ or app/.
#pragma once
#include <string>

namespace sedem::physics {

// DLVO parameters for K_ad (PHYSICS.md §5). Information route to the adhesion coefficient.
struct DlvoParams {
  double hamaker = 1e-20;            // A [J]
  double separation = 4e-10;         // H0 [m]
  double valence = 2;                // z [1]
  double surface_potential = 0.025;  // psi0 [V]
  double temperature = 293;          // T [K]
  double salt_concentration = 1e-3;  // c [mol/L]
  double permittivity = 80;          // relative permittivity eps [1]
  std::string form = "consistent";   // "consistent" | "literal" (eq. 4 as printed)
};

// Inverse Debye length kappa [1/m] of a symmetric z:z electrolyte, kappa^2 = 2 n z^2 e^2/(eps eps0 k_B T),
// n = 1000 N_A c. The paper's eq. (4) uses kappa/sqrt(2) (no factor 2), see dlvo_adhesion.
double debye_kappa(const DlvoParams& p);

// K_ad [N/m] in the R_ad = 2R* convention of §5; p.form selects the formula:
//   "consistent": K_ad = A/(12 H0^2) - pi (64 k_B T n gamma^2/kappa) exp(-kappa H0), gamma = tanh(z e psi0/(4 k_B T));
//   "literal":    K_ad = A/(6 H0^2) - (4 pi z^2 e^2/(k_B T)) psi0^2 (n/kappa_lit) exp(-kappa_lit H0),
//                 kappa_lit^2 = n z^2 e^2/(eps eps0 k_B T) = kappa^2/2 (eq. 4 as printed, erratum E4).
// The literal Debye convention is the one that reproduces §5's 0.010 -> 0.0059 N/m over c = 1e-4 -> 1e-1 mol/L;
// with the consistent kappa the printed formula would give 0.010 -> 0.0079 N/m.
// Negative results (double-layer repulsion dominating) are returned as is; the caller decides.
double dlvo_adhesion(const DlvoParams& p);

// A few lines for `sedem check`: both forms, the Debye length and the selected value.
std::string dlvo_report(const DlvoParams& p);

}  // namespace sedem::physics
