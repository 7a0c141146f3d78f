// Physical constants and unit helpers. Everything in sedem is SI (m, kg, s, N, Pa).
#pragma once

namespace sedem::units {

inline constexpr double pi = 3.14159265358979323846;
inline constexpr double boltzmann = 1.380649e-23;                // [J/K]
inline constexpr double elementary_charge = 1.602176634e-19;     // [C]
inline constexpr double avogadro = 6.02214076e23;                // [1/mol]
inline constexpr double vacuum_permittivity = 8.8541878128e-12;  // [F/m]
inline constexpr double standard_gravity = 9.81;                 // [m/s^2], the seed paper's value

}  // namespace sedem::units
