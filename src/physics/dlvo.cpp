// DLVO adhesion coefficient, consistent Derjaguin form and the seed paper's eq. (4) as printed (PHYSICS.md §5).
#include "physics/dlvo.hpp"

#include <fmt/format.h>

#include <cmath>

#include "core/units.hpp"

namespace sedem::physics {
namespace {

using namespace sedem::units;

double thermal_energy(const DlvoParams& p) { return boltzmann * p.temperature; }               // k_B T [J]
double number_density(const DlvoParams& p) { return 1000 * avogadro * p.salt_concentration; }  // n [1/m^3]

double consistent_form(const DlvoParams& p) {
  const double kt = thermal_energy(p), n = number_density(p), kappa = debye_kappa(p);
  const double gamma = std::tanh(p.valence * elementary_charge * p.surface_potential / (4 * kt));
  return p.hamaker / (12 * p.separation * p.separation) -
         pi * (64 * kt * n * gamma * gamma / kappa) * std::exp(-kappa * p.separation);
}

double literal_form(const DlvoParams& p) {
  const double kt = thermal_energy(p), n = number_density(p), kappa = debye_kappa(p) / std::sqrt(2.0);
  const double ze = p.valence * elementary_charge;
  return p.hamaker / (6 * p.separation * p.separation) - (4 * pi * ze * ze / kt) * p.surface_potential *
                                                             p.surface_potential * (n / kappa) *
                                                             std::exp(-kappa * p.separation);
}

}  // namespace

double debye_kappa(const DlvoParams& p) {
  const double ze = p.valence * elementary_charge;
  return std::sqrt(2 * number_density(p) * ze * ze / (p.permittivity * vacuum_permittivity * thermal_energy(p)));
}

double dlvo_adhesion(const DlvoParams& p) { return p.form == "literal" ? literal_form(p) : consistent_form(p); }

std::string dlvo_report(const DlvoParams& p) {
  return fmt::format(
      "DLVO (PHYSICS.md §5): A = {:g} J, H0 = {:g} m, z = {:g}, psi0 = {:g} V, T = {:g} K, c = {:g} mol/L, eps = {:g}\n"
      "  Debye length 1/kappa = {:.4g} m (eq. 4 as printed: {:.4g} m)\n"
      "  K_ad consistent = {:.4g} N/m, literal eq. (4) = {:.4g} N/m; using \"{}\": {:.4g} N/m\n",
      p.hamaker, p.separation, p.valence, p.surface_potential, p.temperature, p.salt_concentration, p.permittivity,
      1 / debye_kappa(p), std::sqrt(2.0) / debye_kappa(p), consistent_form(p), literal_form(p), p.form,
      dlvo_adhesion(p));
}

}  // namespace sedem::physics
