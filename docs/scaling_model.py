#!/usr/bin/env python3
"""Performance model of sedem's MPI decomposition for a large filter cake (docs/scaling.md).

Strong scaling (N = 1e8 fixed) and weak scaling (N/P = 1e5 and 1e6) over P ranks. The domain is cut by recursive
coordinate bisection (RCB), computed here box by box, or into z-slabs. Per step and rank:
  compute = lambda (N_own + w_g G) / T + (N_own + G) / (k_rb R) + N_own c_cake / k_cake
  comm    = m alpha + 48 G / beta + [2 m alpha + (120 G + 400 M) / beta] / k_rb + 3 * 2 alpha log2 P
with G the ghosts, m the neighbour ranks and M the migrants (bound) of the rank. The step time is the largest rank's
(no overlap of communication and compute). "As implemented" adds the piston sum (an allgather of the piston
contacts, then sorted and summed by id on every rank, every step) and the cake update (an allgather of all particles
and the O(N) cake pass on every rank, every k_cake steps). "Target" replaces both by reductions of a few values.

Standard library + numpy + matplotlib. Run: python3 docs/scaling_model.py   (writes docs/figures/scaling_model.png)
"""
import argparse
import math
import os

import numpy as np

# ---- inputs ----------------------------------------------------------------------------------------------------
R_PART = 5e-6          # particle radius [m] (monodisperse)
SKIN_FACTOR = 0.3      # Verlet skin s = 0.3 r [1]
C_SOLID = 0.6          # solid fraction of the cake [1]
ASPECT = 0.25          # H / W of the cake [1]
N_STRONG = 1e8         # particles, strong scaling
T_CORE = 6.9e6         # particle-steps/s per core (settled bed, N = 2000, 1 thread, bench/results.csv)
R_BUILD = 1.47e6       # particles/s of a pair-list build (BM_PairListBuild, CPU time, bench/micro_results.json)
C_CAKE = 12.8e-9       # s per particle of update_cake (measured on this VM, 2e6 particles, best of 5)
C_SORT = 61e-9         # s per entry of a std::sort + sum by id of 2.8e5 contributions (measured on this VM)
ALPHA = 2e-6           # latency per message [s]
BETA = 10e9            # bandwidth per link [B/s]
N_ALLREDUCE = 3        # allreduces per step
K_REBUILD = 20         # steps between neighbour-list builds
K_CAKE = 50            # cake_interval (default) [steps]
IMBALANCE = 1.05       # mean max/mean owned count between rebalances (trigger 1.10)
GHOST_WEIGHT = 1.0     # cost of a ghost relative to an owned particle (1: conservative; pair work alone ~0.19)
B_GHOST_STEP = 48      # B per ghost per step: x, v
B_GHOST_BUILD = 120    # B per ghost per build: 13 doubles + 2 ints
B_MIGRANT = 400        # B per migrant: particle + ~6 contact-history rows
B_ALLPART = 44         # B per particle of Domain::all_particles: x, y, z, r (double), id (int64), species (int32)
B_CONTRIB = 32         # B per piston contribution: id + 3 doubles
PISTON_TOUCH = 0.5     # fraction of a particle layer (n 2r W^2) touching the piston
B_SNAPSHOT = 150       # B per particle of an output snapshot
B_CHECKPOINT = 803     # B per particle of the in-memory checkpoint image (1747 - 944, bench/results.csv)
B_PARTICLES = 108      # B per particle of the Particles arrays (12 doubles + int64 + int32)
B_SYSTEM = 944         # B per particle of a stepping System (bench/results.csv, settled bed)
WRITE_BW = 1e9         # single-stream write bandwidth of rank 0 [B/s] (assumption)

P_TABLE = [64, 128, 256, 512, 1024]
P_FIG = [2 ** k for k in range(0, 11)]


def geometry(n_particles, r):
    n = C_SOLID / (4.0 / 3.0 * math.pi * r ** 3)
    w = (n_particles / (n * ASPECT)) ** (1.0 / 3.0)
    return n, w, ASPECT * w


def rcb(lo, hi, p):
    """Boxes of a count-balanced RCB of a uniform box: cut the longest extent in the ratio of the rank counts."""
    if p == 1:
        return [(lo, hi)]
    ext = hi - lo
    ax = int(np.argmax(ext))
    p1 = p // 2
    cut = lo[ax] + ext[ax] * p1 / p
    hi1, lo2 = hi.copy(), lo.copy()
    hi1[ax] = lo2[ax] = cut
    return rcb(lo, hi1, p1) + rcb(lo2, hi, p - p1)


def rcb_ranks(p, w, hgt, h):
    """Per rank: owned volume, halo volume (clipped at the walls), neighbour count."""
    boxes = rcb(np.zeros(3), np.array([w, w, hgt]), p)
    lo = np.array([b[0] for b in boxes])
    hi = np.array([b[1] for b in boxes])
    dom = np.array([w, w, hgt])
    vol = np.prod(hi - lo, axis=1)
    halo = np.prod(np.minimum(hi + h, dom) - np.maximum(lo - h, 0.0), axis=1) - vol
    nbr = np.zeros(p, dtype=int)
    tol = 1e-12 * w
    for i in range(p):
        ov = np.minimum(hi[i] + h, hi) - np.maximum(lo[i] - h, lo)
        hit = np.all(ov > tol, axis=1)
        hit[i] = False
        nbr[i] = int(hit.sum())
    return vol, halo, nbr


def slab_ranks(p, w, hgt, h):
    t = hgt / p
    vol = np.full(p, w * w * t)
    halo = np.full(p, 2 * w * w * h)
    if p == 1:
        halo[:] = 0
    else:
        halo[0] = halo[-1] = w * w * h
    nbr = np.full(p, min(2, p - 1))
    nbr[0] = nbr[-1] = min(1, p - 1)
    return vol, halo, nbr, t >= h


def log2(p):
    return math.log2(p) if p > 1 else 0.0


def step_time(n_total, p, decomp, r, today):
    s = SKIN_FACTOR * r
    h = 2 * r + s
    n, w, hgt = geometry(n_total, r)
    feasible = True
    if decomp == "rcb":
        vol, halo, nbr = rcb_ranks(p, w, hgt, h)
    else:
        vol, halo, nbr, feasible = slab_ranks(p, w, hgt, h)
    own = n * vol
    ghosts = n * halo
    migrants = ghosts * (s / 2) / h  # bound: every particle within s/2 of an inner face crosses it
    lam = IMBALANCE if p > 1 else 1.0
    comp_own = lam * own / T_CORE + own / (K_REBUILD * R_BUILD) + own * C_CAKE / K_CAKE
    comp_ghost = lam * GHOST_WEIGHT * ghosts / T_CORE + ghosts / (K_REBUILD * R_BUILD)
    halo_t = nbr * ALPHA + B_GHOST_STEP * ghosts / BETA
    halo_t += (2 * nbr * ALPHA + (B_GHOST_BUILD * ghosts + B_MIGRANT * migrants) / BETA) / K_REBUILD
    k = int(np.argmax(comp_own + comp_ghost + halo_t))
    allred = N_ALLREDUCE * 2 * ALPHA * log2(p)
    n_touch = PISTON_TOUCH * n * 2 * r * w * w
    if today and p > 1:
        frac = (p - 1) / p
        piston = ALPHA * log2(p) + frac * B_CONTRIB * n_touch / BETA + n_touch * C_SORT
        cake = (ALPHA * log2(p) + frac * B_ALLPART * n_total / BETA + (n_total - own[k]) * C_CAKE) / K_CAKE
    else:  # two exact reductions: 3 values per step, the slab volumes every K_CAKE steps
        piston = 2 * ALPHA * log2(p)
        bins = math.ceil(hgt / (2 * r)) + 1
        cake = (2 * ALPHA * log2(p) + 2 * 8 * bins / BETA) / K_CAKE
    parts = {
        "owned": comp_own[k], "ghost": comp_ghost[k], "halo": halo_t[k], "allreduce": allred,
        "piston": piston, "cake": cake,
    }
    return {
        "t": sum(parts.values()), "parts": parts, "own": own.mean(), "ghost_max": ghosts.max(),
        "ratio_mean": float(np.mean(ghosts / own)), "ratio_max": float(np.max(ghosts / own)),
        "nbr_max": int(nbr.max()), "feasible": feasible, "w": w, "h": hgt, "n_touch": n_touch,
    }


def fmt_t(t):
    return f"{t * 1e3:.2f}" if t < 10 else f"{t:.3g} s"


def strong(r, p_list, decomp="rcb"):
    t1 = step_time(N_STRONG, 1, "rcb", r, False)["t"]
    rows = []
    for p in p_list:
        a = step_time(N_STRONG, p, decomp, r, False)
        b = step_time(N_STRONG, p, decomp, r, True)
        rows.append((p, a, b, t1 / (p * a["t"]), t1 / (p * b["t"])))
    return t1, rows


def weak(r, per_rank, p_list):
    t1 = step_time(per_rank, 1, "rcb", r, False)["t"]
    rows = []
    for p in p_list:
        a = step_time(per_rank * p, p, "rcb", r, False)
        b = step_time(per_rank * p, p, "rcb", r, True)
        rows.append((p, a, b, t1 / a["t"], t1 / b["t"]))
    return t1, rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--radius", type=float, default=R_PART, help="particle radius [m]")
    ap.add_argument("--no-figure", action="store_true")
    args = ap.parse_args()
    r = args.radius
    n, w, hgt = geometry(N_STRONG, r)
    h = (2 + SKIN_FACTOR) * r
    print(f"r = {r:g} m, skin = {SKIN_FACTOR * r:g} m, halo h = {h:g} m, n = {n:.4g} 1/m^3")
    print(f"N = {N_STRONG:.0e}: W = {w * 1e3:.3f} mm, H = {hgt * 1e3:.3f} mm "
          f"({w / (2 * r):.0f} x {w / (2 * r):.0f} x {hgt / (2 * r):.0f} diameters)")

    t1, rows = strong(r, P_TABLE)
    print(f"\nStrong scaling, N = {N_STRONG:.0e}, RCB; t(1) = {t1:.3g} s/step")
    print("| P | N/P | ghosts/rank (max) | ghost/owned mean / max | nbr ranks (max) | t/step target [ms] "
          "| E target | t/step today [ms] | E today |")
    print("|---|---|---|---|---|---|---|---|---|")
    for p, a, b, ea, eb in rows:
        print(f"| {p} | {a['own']:.3g} | {a['ghost_max']:.3g} | {a['ratio_mean']:.3f} / {a['ratio_max']:.3f} "
              f"| {a['nbr_max']} | {fmt_t(a['t'])} | {ea:.2f} | {fmt_t(b['t'])} | {eb:.2f} |")

    _, srows = strong(r, P_TABLE, "slab")
    print("\nStrong scaling, z-slabs (target costs)")
    print("| P | slab thickness / h | ghost/owned (max) | E |")
    print("|---|---|---|---|")
    for p, a, _, ea, _ in srows:
        thick = hgt / p / h
        e = f"{ea:.2f}" if a["feasible"] else "n/a (slab thinner than h)"
        print(f"| {p} | {thick:.2f} | {a['ratio_max']:.2f} | {e} |")

    print("\nWeak scaling, RCB")
    print("| N/P | P | N | ghost/owned mean / max | t/step target [ms] | E target | t/step today [ms] "
          "| E today |")
    print("|---|---|---|---|---|---|---|---|")
    for per in (1e5, 1e6):
        t1w, wrows = weak(r, per, P_TABLE)
        print(f"| {per:.0e} | 1 | {per:.3g} | 0 | {fmt_t(t1w)} | 1 | {fmt_t(t1w)} | 1 |")
        for p, a, b, ea, eb in wrows:
            print(f"| {per:.0e} | {p} | {per * p:.3g} | {a['ratio_mean']:.3f} / {a['ratio_max']:.3f} "
                  f"| {fmt_t(a['t'])} | {ea:.2f} | {fmt_t(b['t'])} | {eb:.2f} |")

    a = rows[-1][1]
    b = rows[-1][2]
    print(f"\nBreakdown at P = {P_TABLE[-1]}, N = {N_STRONG:.0e} [ms/step]:")
    for key in a["parts"]:
        print(f"  {key:9s} target {a['parts'][key] * 1e3:8.3f}   today {b['parts'][key] * 1e3:8.3f}")
    allred = N_ALLREDUCE * 2 * ALPHA * math.log2(P_TABLE[-1])
    print(f"Allreduce latency = 10 % of the owned compute at N/P = {10 * allred * T_CORE / IMBALANCE:.3g}")
    print(f"Piston contacts: {a['n_touch']:.3g} -> {B_CONTRIB * a['n_touch'] / 1e6:.3g} MB gathered per step, "
          f"sort+sum {a['n_touch'] * C_SORT * 1e3:.3g} ms per step on every rank")
    print(f"Cake allgather: {B_ALLPART * N_STRONG / 1e9:.3g} GB to every rank every {K_CAKE} steps; "
          f"cake pass {N_STRONG * C_CAKE:.3g} s on every rank")
    snap = B_SNAPSHOT * N_STRONG
    t_snap = snap / BETA + snap / WRITE_BW
    print(f"Snapshot on rank 0: {snap / 1e9:.3g} GB, >= {t_snap:.3g} s "
          f"(= {t_snap / a['t']:.0f} steps at P = {P_TABLE[-1]}); "
          f"checkpoint image {B_CHECKPOINT * N_STRONG / 1e9:.3g} GB")
    print(f"Replicated start: >= {B_PARTICLES * N_STRONG / 1e9:.3g} GB per rank (Particles), "
          f"{B_SYSTEM * N_STRONG / 1e9:.3g} GB with a full serial System; "
          f"stepping needs {B_SYSTEM * (a['own'] + a['ghost_max']) / 1e9:.3g} GB per rank at P = {P_TABLE[-1]}")

    print(f"\nSensitivity of E target at P = {P_TABLE[-1]}, N = {N_STRONG:.0e} (base {rows[-1][3]:.2f}):")
    for name, val, label in (("GHOST_WEIGHT", 0.19, "ghost weight 0.19 (pair work only)"),
                             ("SKIN_FACTOR", 0.4, "skin 0.4 r (the loader's default 0.2 d)"),
                             ("IMBALANCE", 1.10, "imbalance 1.10 throughout"),
                             ("BETA", 1e9, "bandwidth 1 GB/s"), ("ALPHA", 20e-6, "latency 20 us")):
        old = globals()[name]
        globals()[name] = val
        print(f"  {label:40s} E = {strong(r, P_TABLE[-1:])[1][0][3]:.2f}")
        globals()[name] = old

    if args.no_figure:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(1, 3, figsize=(14, 4.2))
    _, fr = strong(r, P_FIG)
    _, fs = strong(r, P_FIG, "slab")
    ps = [x[0] for x in fr]
    ax[0].plot(ps, [x[3] for x in fr], "o-", label="RCB, target")
    ax[0].plot(ps, [x[4] for x in fr], "s--", label="RCB, today")
    ax[0].plot([x[0] for x in fs if x[1]["feasible"]], [x[3] for x in fs if x[1]["feasible"]], "^:",
               label="z-slabs, target")
    ax[0].set(xscale="log", xlabel="ranks P", ylabel="efficiency t(1) / (P t(P))", ylim=(0, 1.05),
              title=f"strong scaling, N = {N_STRONG:.0e}")
    ax[0].set_xticks(ps, [str(x) for x in ps], fontsize=7)
    ax[0].legend(fontsize=8)
    ax[0].grid(alpha=0.3)
    pw = [2 ** k for k in range(6, 11)]
    for per, style, col in ((1e5, "o", "C0"), (1e6, "s", "C1")):
        _, wr = weak(r, per, pw)
        ax[1].plot(pw, [x[3] for x in wr], style + "-", color=col, label=f"N/P = {per:.0e}, target")
        ax[1].plot(pw, [x[4] for x in wr], style + "--", color=col, mfc="none",
                   label=f"N/P = {per:.0e}, today")
    ax[1].set(xscale="log", xlabel="ranks P", ylabel="efficiency t(1, N/P) / t(P, N)", ylim=(0, 1.05),
              title="weak scaling")
    ax[1].set_xticks(pw, [str(x) for x in pw])
    ax[1].legend(fontsize=8)
    ax[1].grid(alpha=0.3)
    keys = ["owned", "ghost", "halo", "allreduce", "piston", "cake"]
    x = np.arange(len(P_TABLE))
    for off, today, hatch in ((-0.2, False, ""), (0.2, True, "//")):
        bottom = np.zeros(len(P_TABLE))
        for ci, key in enumerate(keys):
            vals = np.array([step_time(N_STRONG, p, "rcb", r, today)["parts"][key] * 1e3 for p in P_TABLE])
            ax[2].bar(x + off, vals, 0.38, bottom=bottom, color=f"C{ci}", hatch=hatch,
                      label=key if not today else None, edgecolor="k", linewidth=0.3)
            bottom += vals
    ax[2].set_xticks(x, [str(p) for p in P_TABLE])
    ax[2].set(xlabel="ranks P (left: target, right hatched: today)", ylabel="time per step [ms]",
              title=f"strong scaling, N = {N_STRONG:.0e}: step time by part")
    ax[2].legend(fontsize=8, ncol=2)
    fig.tight_layout()
    out = os.path.join(os.path.dirname(os.path.abspath(__file__)), "figures", "scaling_model.png")
    os.makedirs(os.path.dirname(out), exist_ok=True)
    fig.savefig(out, dpi=130)
    print(f"\nwrote docs/figures/{os.path.basename(out)}")


if __name__ == "__main__":
    main()
