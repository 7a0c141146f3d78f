// Drag on a sphere among others (the column coupling, MODEL.md §17): the correlations as the normalised drag
// F = F_d / (3 pi mu0 d U), U = (1 - phi) |u_f - v| the superficial slip velocity and F_d the force of the fluid on
// the particle beyond the mean pressure gradient's -V dp/dz; and Richardson–Zaki's hindered settling, the check.
#pragma once
#include <algorithm>
#include <cmath>

namespace sedem::physics {

enum class DragCorrelation { kBeetstra, kDiFelice };

// The column coupling's settings (integrate/fluid_column.hpp).
struct ColumnConfig {
  DragCorrelation correlation = DragCorrelation::kBeetstra;
  double slab_height = 0;    // h [m]
  double viscosity = 0;      // mu0 [Pa s]
  double fluid_density = 0;  // rho_f [kg/m^3] (the Reynolds number of the correlation)
};


// Beetstra, van der Hoef & Kuipers (2007), AIChE J. 53:489, eq. (11), fitted to lattice-Boltzmann flow through
// random arrays for 0 <= phi <= 0.6 and Re <= 1000, Re = rho_f d U / mu0:
//   F = 10 phi/(1-phi)^2 + (1-phi)^2 (1 + 1.5 sqrt(phi))
//       + 0.413 Re / (24 (1-phi)^2) * [1/(1-phi) + 3 phi (1-phi) + 8.4 Re^-0.343] / [1 + 10^(3 phi) Re^-(1+4 phi)/2].
// F(0, 0) = 1 exactly (Stokes), and the first term is Carman–Kozeny (180 phi^2 / ((1-phi)^3 d^2) per unit U mu0).
// The inertial fraction is multiplied through by Re^((1+4 phi)/2), so that it is finite (0) at Re = 0.
inline double beetstra_drag_factor(double phi, double re) {
  const double e = 1 - phi;
  const double viscous = 10 * phi / (e * e) + e * e * (1 + 1.5 * std::sqrt(phi));
  if (!(re > 0)) return viscous;
  const double q = 0.5 * (1 + 4 * phi);
  const double rq = std::pow(re, q);
  const double inertial = 0.413 / (24 * e * e) * (re * rq * (1 / e + 3 * phi * e) + 8.4 * std::pow(re, 1 - 0.343) * rq) /
                          (rq + std::pow(10.0, 3 * phi));
  return viscous + inertial;
}

// Di Felice (1994), Int. J. Multiphase Flow 20:153: the unhindered drag at the superficial slip U times the voidage
// function eps^-chi, F_d = (1/8) C_D rho_f pi d^2 U^2 eps^-chi, eps = 1 - phi, with Dallavalle's
// C_D = (0.63 + 4.8/sqrt(Re))^2 and chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2). In the form F:
//   F = (0.63 sqrt(Re) + 4.8)^2 / 24 * eps^-chi,
// 0.96 at phi = 0, Re -> 0 (Dallavalle's curve is 4 % below Stokes there), chi -> 3.7.
inline double di_felice_drag_factor(double phi, double re) {
  const double e = 1 - phi;
  const double root = std::sqrt(std::max(re, 0.0));
  const double single = (0.63 * root + 4.8) * (0.63 * root + 4.8) / 24;
  const double lg = re > 0 ? 1.5 - std::log10(re) : 0.0;
  const double chi = re > 0 ? 3.7 - 0.65 * std::exp(-0.5 * lg * lg) : 3.7;
  return single * std::pow(e, -chi);
}

inline double drag_factor(DragCorrelation c, double phi, double re) {
  return c == DragCorrelation::kDiFelice ? di_felice_drag_factor(phi, re) : beetstra_drag_factor(phi, re);
}

// Richardson & Zaki (1954), Trans. Instn Chem. Engrs 32:35: a uniform suspension settles at v = v_t (1 - phi)^n,
// v_t the terminal speed of one particle, with their exponent for a wide vessel (d/D -> 0), Re_t = rho_f d v_t / mu0:
// n = 4.65 (Re_t < 0.2), 4.35 Re_t^-0.03 (0.2-1), 4.45 Re_t^-0.1 (1-500), 2.39 (> 500). The reported low-Re exponents
// scatter from 4.65 (Richardson–Zaki) to 5.1 (Garside & Al-Dibouni 1977): about +-0.2 in n, i.e. +-7 % of v at
// phi = 0.3. A check of the column coupling, not used by it.
inline double richardson_zaki_exponent(double re_terminal) {
  if (re_terminal < 0.2) return 4.65;
  if (re_terminal < 1) return 4.35 * std::pow(re_terminal, -0.03);
  if (re_terminal < 500) return 4.45 * std::pow(re_terminal, -0.1);
  return 2.39;
}
inline double richardson_zaki(double phi, double exponent) { return std::pow(1 - phi, exponent); }

}  // namespace sedem::physics
