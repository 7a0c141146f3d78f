// Micro-benchmarks: the contact law, the pair-list build, whole steps of a settled bed and a suspension, and a
// stand-alone drag + velocity-Verlet kernel (the floor of a contact-free step).
// Throughput is reported as items (contacts, particles, particle-steps) per second. Kernels that run OpenMP loops
// (pair-list build, whole steps) are timed in wall-clock time (UseRealTime): the default, the benchmark thread's CPU
// time, leaves out the other threads and the time spent waiting for them, and overstated the rates.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "integrate/system.hpp"
#include "io/csv.hpp"
#include "core/random.hpp"
#include "physics/contact/contact_batch.hpp"
#include "physics/contact/contact_law.hpp"
#include "scenario/build_system.hpp"
#include "scenario/insertion.hpp"
#include "validation/checks.hpp"

namespace sedem {
namespace {

// The anchors' settled bed (bench/inputs/settled_2000.csv) at E = 1e11, k_fr = 0.1, B = 0.9, fixed dt 2e-8 s.
System settled_bed() {
  Scenario s = validation::base_scenario();
  s.fixed_concentration = 0.1;
  s.skin = 2e-5;
  const auto file = std::filesystem::path(SEDEM_SOURCE_DIR) / "bench" / "inputs" / "settled_2000.csv";
  const io::ParticleCsv rows = io::read_particle_csv(file);
  Particles p;
  p.resize(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    p.x[i] = rows.x[i];
    p.y[i] = rows.y[i];
    p.z[i] = rows.z[i];
    p.radius[i] = rows.radius[i];
    p.id[i] = static_cast<std::int64_t>(i);
  }
  System sys = build_system(s, std::move(p));
  sys.set_fixed_dt(2e-8);
  return sys;
}

// A random suspension at C = 0.105 in a box of base 1 mm x sqrt(N/2000), 10 mm tall (as the anchors' suspensions).
System suspension(std::int64_t n) {
  Scenario s = validation::base_scenario();
  s.width = 1e-3 * std::sqrt(static_cast<double>(n) / 2000.0);
  s.height = 1e-2;
  s.species[0].count = n;
  s.fixed_concentration = 0.1;
  s.skin = 2e-5;
  System sys = build_system(s, build_particles(s));
  sys.set_fixed_dt(2e-8);
  return sys;
}

void BM_ContactForce(benchmark::State& state) {
  const physics::PairParams p{3.47e8, 1e7, 2e-3, 0.9, 0.1, 0.0, 0.0};
  const physics::LawSettings s{};
  double x = 1e-12, y = 0, z = 0;
  std::uint8_t u = 0;
  double delta = 3e-11;
  for (auto _ : state) {
    auto c = physics::contact_force({0.6, 0.0, 0.8, delta}, {1e-6, -2e-6, 5e-7}, 2e-8, p, s, {x, y, z, u});
    benchmark::DoNotOptimize(c);
    delta += 1e-25;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ContactForce);

// The pair law over one batch of 64 touching contacts of a settled bed's kind (random normals, overlaps of
// 1e-11..1e-9 m, slow sliding, springs half set), vectorized (arg 1, the dispatched target) and lane by lane through
// the scalar law (arg 0): items = contacts, so the report's items/s is the inverse of ns per contact.
void BM_PairBatch(benchmark::State& state) {
  using physics::ContactBatch;
  const bool simd = state.range(0) != 0;
  static ContactBatch start;
  Rng rng(11);
  const physics::PairParams p{3.47e8, 5.2e8, 2e-3, 0.9, 0.1, 0.0, 1e9};
  for (std::size_t l = 0; l < ContactBatch::kLanes; ++l) {
    double x = rng.normal(), y = rng.normal(), z = rng.normal();
    const double dist = 1e-4 - std::pow(10.0, rng.uniform(-11, -9)), scale = dist / std::sqrt(x * x + y * y + z * z);
    start.dx[l] = x * scale;
    start.dy[l] = y * scale;
    start.dz[l] = z * scale;
    start.d2[l] = start.dx[l] * start.dx[l] + start.dy[l] * start.dy[l] + start.dz[l] * start.dz[l];
    start.reach[l] = 1e-4;
    start.vx[l] = 1e-6 * rng.normal();
    start.vy[l] = 1e-6 * rng.normal();
    start.vz[l] = 1e-6 * rng.normal();
    const double xi = l % 2 ? 1e-10 : 0.0;
    start.xi_x[l] = xi * rng.normal();
    start.xi_y[l] = xi * rng.normal();
    start.xi_z[l] = xi * rng.normal();
    start.unloading[l] = l % 3 == 0;
  }
  start.uniform = &p;
  static ContactBatch b;
  b = start;  // then the law runs on its own history, step after step
  const physics::LawSettings law{};
  for (auto _ : state) {
    if (simd)
      physics::pair_forces(b, ContactBatch::kLanes, law, 2e-8);
    else
      physics::pair_forces_scalar(b, ContactBatch::kLanes, law, 2e-8);
    benchmark::DoNotOptimize(b.fx[0]);
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(ContactBatch::kLanes));
  state.SetLabel(simd ? "vector law, " + physics::simd_target() : "scalar law");
}
BENCHMARK(BM_PairBatch)->Arg(0)->Arg(1);

void BM_PairListBuild(benchmark::State& state) {
  System sys = settled_bed();
  neighbor::PairListBuilder builder;
  neighbor::PairList list;
  for (auto _ : state) {
    builder.build(sys.particles(), {1e-3, false}, 2e-5, 5e-5, list);
    benchmark::DoNotOptimize(list.neighbors.data());
  }
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sys.particles().size()));
  state.counters["entries_per_particle"] =
      static_cast<double>(list.entries()) / static_cast<double>(sys.particles().size());
}
BENCHMARK(BM_PairListBuild)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_StepSettledBed(benchmark::State& state) {
  System sys = settled_bed();
  for (auto _ : state) sys.step();
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sys.particles().size()));
}
BENCHMARK(BM_StepSettledBed)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_StepSuspension(benchmark::State& state) {
  System sys = suspension(state.range(0));
  for (auto _ : state) sys.step();
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(sys.particles().size()));
}
BENCHMARK(BM_StepSuspension)->Arg(2000)->Arg(20000)->Arg(200000)->Unit(benchmark::kMicrosecond)->UseRealTime();

// The per-particle work of a contact-free step written as one fused loop over the structure of arrays, without the
// pair list, walls or the engine's separate passes: body force + Stokes drag, two half-kicks, drift, the largest
// displacement since the list build, and the largest |v| and |a| for the dt controller. What a suspension step
// could cost if the engine fused its loops (compare BM_StepSuspension at the same N).
void BM_DragIntegration(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  System sys = suspension(state.range(0));
  Particles p = sys.particles();
  std::vector<double> x0 = p.x, y0 = p.y, z0 = p.z;
  const double dt = 2e-8, half = 0.5 * dt, weight_factor = 0.6, gz = -9.81, mu = sys.viscosity();
  double shift = 0, vmax = 0, amax = 0;
  for (auto _ : state) {
    double s2 = 0, v2 = 0, a2 = 0;
#pragma omp simd reduction(max : s2, v2, a2)
    for (std::size_t i = 0; i < n; ++i) {
      const double drag = 6 * 3.141592653589793 * mu * p.radius[i], a = half * p.inv_mass[i];
      double vx = p.vx[i] + a * p.fx[i], vy = p.vy[i] + a * p.fy[i], vz = p.vz[i] + a * p.fz[i];
      const double x = p.x[i] + dt * vx, y = p.y[i] + dt * vy, z = p.z[i] + dt * vz;
      const double ux = x - x0[i], uy = y - y0[i], uz = z - z0[i];
      s2 = std::max(s2, ux * ux + uy * uy + uz * uz);
      const double fx = -drag * vx, fy = -drag * vy, fz = p.mass[i] * weight_factor * gz - drag * vz;
      vx += a * fx;
      vy += a * fy;
      vz += a * fz;
      p.x[i] = x;
      p.y[i] = y;
      p.z[i] = z;
      p.vx[i] = vx;
      p.vy[i] = vy;
      p.vz[i] = vz;
      p.fx[i] = fx;
      p.fy[i] = fy;
      p.fz[i] = fz;
      v2 = std::max(v2, vx * vx + vy * vy + vz * vz);
      a2 = std::max(a2, (fx * fx + fy * fy + fz * fz) * p.inv_mass[i] * p.inv_mass[i]);
    }
    shift = std::max(shift, s2);
    vmax = std::max(vmax, v2);
    amax = std::max(amax, a2);
    benchmark::DoNotOptimize(p.x.data());
  }
  benchmark::DoNotOptimize(shift + vmax + amax);
  state.SetItemsProcessed(state.iterations() * static_cast<std::int64_t>(n));
}
BENCHMARK(BM_DragIntegration)->Arg(2000)->Arg(200000)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace sedem

BENCHMARK_MAIN();
