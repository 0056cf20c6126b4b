#!/usr/bin/env python3
"""The direct measurements of a coarse-grained chute against a fitted model.

Usage: python3 direct_compare.py DATASET FIT.json [T_MIN [T_MAX]]

DATASET: a folder written by `segflow coarse-grain` (profiles.csv, and direct.csv with
w_s, D_msd and their errors); FIT.json: `segflow fit DATASET --json` of a model made of
`asymmetric`, `diffusion_scale` and optionally `pressure_scaling` (the consensus model of
docs/validation.md). Only the standard library is used.

The model (docs/models.md): D = D0 = k_D R1^2 gbar(t) (uniform in depth),
w = (D0 / R1) (1 - dbar) [beta + alpha (1 - c)] G_p(y), G_p = (lam + H / (2 d_m)) /
(lam + (H - y) / d_m). The dataset's w_s is the small spheres' net velocity relative to the
mixture, advection and diffusion together: -F / c = w + D (dc/dy) / c. So the comparison is
made twice: the net velocity (the model's w + D_model (dc/dy)/c at the measured c against
w_s), and the advective part (w against w_s - D_msd (dc/dy)/c). dc/dy by central
differences between bin centres. Rows: the bins the fit compared (its observed_bins), the
profile times in [T_MIN, T_MAX] (default: every window after the initial profile).
"""

import csv
import json
import math
import sys
import tomllib
from pathlib import Path


def main() -> None:
    ds_dir, fit_path = Path(sys.argv[1]), Path(sys.argv[2])
    t_min = float(sys.argv[3]) if len(sys.argv) > 3 else 0.0
    t_max = float(sys.argv[4]) if len(sys.argv) > 4 else math.inf
    meta = tomllib.loads((ds_dir / "dataset.toml").read_text())
    d_s, d_l = meta["mixture"]["d_small"], meta["mixture"]["d_large"]
    height = meta["flow"]["height"]
    fit = json.loads(fit_path.read_text())
    par = {k: v["value"] for k, v in fit["params"].items()}
    beta, alpha, k_d = par.get("beta", 1.0), par.get("alpha", 0.0), fit["k_D"]
    lam = par.get("lambda")
    observed = set(fit["observed_bins"])
    r1, dbar, d_m = 0.5 * d_s, d_s / d_l, 0.5 * (d_s + d_l)
    rows = list(csv.DictReader(open(ds_dir / "profiles.csv")))
    err = list(csv.DictReader(open(ds_dir / "direct.csv")))
    times = sorted({float(r["t"]) for r in rows})
    nb = len(rows) // len(times)
    out = []
    for ti, t in enumerate(times):
        if ti == 0 or t < t_min or t > t_max:  # the initial profile repeats the first window
            continue
        block = rows[ti * nb:(ti + 1) * nb]
        eblock = err[ti * nb:(ti + 1) * nb]
        y = [float(r["y"]) for r in block]
        c = [float(r["c"]) for r in block]
        g = [float(r["gamma_dot"]) for r in block]
        gbar = sum(g) / nb
        d0 = k_d * r1 * r1 * gbar
        for b in range(1, nb - 1):
            if b not in observed:
                continue
            dcdy = (c[b + 1] - c[b - 1]) / (y[b + 1] - y[b - 1])
            gp = 1.0 if lam is None else (lam + height / (2 * d_m)) / (lam + (height - y[b]) / d_m)
            w_model = d0 / r1 * (1 - dbar) * (beta + alpha * (1 - c[b])) * gp
            e = eblock[b]
            if not (e["w_s"] and e["D_msd"]):  # blank: not measured in this bin
                continue
            ws, ws_err = float(e["w_s"]), float(e["w_s_err"] or "nan")
            dm, dm_err = float(e["D_msd"]), float(e["D_msd_err"] or "nan")
            out.append(dict(t=t, b=b, y=y[b], c=c[b], g=g[b], gbar=gbar, ws=ws, ws_err=ws_err,
                            dm=dm, dm_err=dm_err, d0=d0, w_model=w_model,
                            net_model=w_model + d0 * dcdy / c[b],
                            adv=ws - dm * dcdy / c[b]))

    def mean(k):
        return sum(r[k] for r in out) / len(out)

    def se(k):
        # standard error of the mean of the rows' values from their own stated errors
        return math.sqrt(sum(r[k] ** 2 for r in out)) / len(out)

    print(f"rows compared: {len(out)} (bins {sorted(observed)}, t in [{t_min}, {t_max}])")
    print(f"w_s (net, DEM)            {mean('ws'):.3e} +- {se('ws_err'):.1e} m/s")
    print(f"net velocity, model       {mean('net_model'):.3e} m/s")
    print(f"advective part, DEM       {mean('adv'):.3e} m/s  (w_s - D_msd (dc/dy)/c)")
    print(f"w of the model            {mean('w_model'):.3e} m/s")
    print(f"D_msd (DEM)               {mean('dm'):.3e} +- {se('dm_err'):.1e} m^2/s")
    print(f"D0 of the model           {mean('d0'):.3e} m^2/s  (ratio DEM/model "
          f"{mean('dm') / mean('d0'):.2f})")
    kd_local = [r["dm"] / (r1 * r1 * r["g"]) for r in out if r["g"] > 0]
    kd_depth = [r["dm"] / (r1 * r1 * r["gbar"]) for r in out]
    print(f"k_D from D_msd: with the local shear rate {sum(kd_local) / len(kd_local):.3f}, "
          f"with gbar {sum(kd_depth) / len(kd_depth):.3f}; fitted {k_d:.3f}")
    # Depth profile (time mean per bin).
    print("bin  y[mm]  gamma_dot  w_s[mm/s]  adv[mm/s]  w_model[mm/s]  D_msd[1e-6]  D0[1e-6]  "
          "D_msd/(R1^2 gamma_dot)")
    for b in sorted({r["b"] for r in out}):
        rb = [r for r in out if r["b"] == b]
        m = lambda k: sum(r[k] for r in rb) / len(rb)
        print(f"{b:3d}  {1e3 * m('y'):5.1f}  {m('g'):9.2f}  {1e3 * m('ws'):9.3f}  "
              f"{1e3 * m('adv'):9.3f}  {1e3 * m('w_model'):13.3f}  {1e6 * m('dm'):11.2f}  "
              f"{1e6 * m('d0'):8.2f}  {m('dm') / (r1 * r1 * m('g')):.3f}")


if __name__ == "__main__":
    main()
