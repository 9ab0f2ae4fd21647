#!/usr/bin/env python3
"""The fits of docs/tables_revisited.md: error magnitudes from the paper's Tables 4 and 5.

  tables_fit.py analytic
      the derivation's numbers: the LS slope beta(T) of the stage angle that the paper filter's
      bias absorbs per unit rate-proportional error, and Table 5's slope of |e| while moving.

  tables_fit.py check RUNS_CSV...
      the claims of docs/tables_revisited.md on `otsimu bench` of table4_sources.yaml and
      table5_sources.yaml (their runs.csv, any run count from 30 on): exit 1 naming each that fails.

  tables_fit.py fit --x KEY [--k KEY] [--boot N] ENTRY...
      ENTRY = RUNS_CSV::VARIANT_LABEL::PUBLISHED, RUNS_CSV an `otsimu sweep` runs.csv whose grid
      has the key(s), VARIANT_LABEL the scenario variant (the label before the grid part).
      Per entry and grid point (x, k): R = RMS over runs of the `paper` filter's divergence rate
      (as `otsimu bench` prints it). Model: at each k, R^2 = a(k) + b(k) x^2 (least squares over
      the x grid: the noise floor plus the magnitude's share; a, b piecewise linear in k).
      Fit: (x*, k*) = argmin sum_i (ln R_i - ln y_i)^2 over the grid's range.
      Uncertainty: (1) bootstrap over runs (the Monte Carlo error of the R_i); (2) one trial per
      published figure: at the grid point nearest the fit, run j of every entry is one synthetic
      published table (the paper's figures are single trials), refitted; the 16-84 % range of the
      refitted values is what the paper's own tables leave undetermined.
Plain Python 3, no packages.
"""
import bisect
import csv
import math
import random
import sys
from collections import defaultdict

A_DEG = 10.0  # the paper's sine amplitude


def ls_slope(ts, ys):
    n = len(ts)
    mt, my = sum(ts) / n, sum(ys) / n
    return sum((t - mt) * (y - my) for t, y in zip(ts, ys)) / sum((t - mt) ** 2 for t in ts)


def beta(T, P, dt):
    w = 2 * math.pi / P
    ts = [k * dt for k in range(int(round(T / dt)) + 1)]
    return ls_slope(ts, [A_DEG * math.sin(w * t) for t in ts])


def analytic():
    print("Table 4 (P = 5 s): |beta(T)| [deg/s] absorbed per unit rate-proportional error")
    for T in (5, 10, 20):
        w = 2 * math.pi / 5
        closed = 12 * A_DEG / T ** 3 * (math.sin(w * T) / w ** 2 - T * (1 + math.cos(w * T)) / (2 * w))
        print(f"  T = {T:2d} s: continuous {abs(closed):.3f}, sampled at 20 Hz {abs(beta(T, 5, 0.05)):.3f}")
    print("Table 5 (T = 10 s, window 10 s, moving): per unit rate-proportional error [deg/s]")
    for P in (2, 4, 6):
        w, bT = 2 * math.pi / P, beta(10, P, 0.05)
        ts = [10 + k * 0.01 for k in range(1001)]
        e = [A_DEG * (math.sin(w * t) - math.sin(w * 10)) - bT * (t - 10) for t in ts]
        print(f"  P = {P} s: |beta(10)| {abs(bT):.3f}, slope of |e| {ls_slope(ts, [abs(v) for v in e]):+.3f}")


def grid_value(label, key):
    t = [w for w in label.split() if w.startswith(key + "=")]
    return float(t[0].split("=", 1)[1]) if t else None


def load(entries, xkey, kkey):
    cache, out = {}, []
    for path, label, _ in entries:
        if path not in cache:
            cache[path] = [r for r in csv.DictReader(open(path)) if r["filter"] == "paper"]
        d = defaultdict(dict)
        for r in cache[path]:
            v = r["variant"]
            if not v.startswith(label + " "):
                continue
            x = grid_value(v, xkey)
            k = grid_value(v, kkey) if kkey else 0.0
            if x is not None and k is not None:
                d[(x, k)][int(r["run"])] = float(r["divergence_rate_deg_s"])
        if not d:
            sys.exit(f"no `paper` rows of variant '{label}' with {xkey} in {path}")
        out.append(d)
    return out


def rms(v):
    return math.sqrt(sum(r * r for r in v) / len(v))


class Model:
    def __init__(self, d, xs, ks, pick=None):
        self.ks, self.a, self.b, self.dev = ks, [], [], 0.0
        for k in ks:
            R2 = [rms([d[(x, k)][j] for j in pick] if pick else list(d[(x, k)].values())) ** 2 for x in xs]
            u = [x * x for x in xs]
            mu, mw = sum(u) / len(u), sum(R2) / len(R2)
            suu = sum((a - mu) ** 2 for a in u)
            b = max(sum((a - mu) * (c - mw) for a, c in zip(u, R2)) / suu, 0.0) if suu > 0 else 0.0
            self.a.append(mw - b * mu)
            self.b.append(b)
            self.dev = max([self.dev] + [abs(math.sqrt(max(mw - b * mu + b * v, 1e-30) / r2) - 1) for v, r2 in zip(u, R2)])

    def R(self, x, k):
        ks, i, w = self.ks, 0, 0.0
        if len(ks) > 1:
            i = min(max(bisect.bisect_right(ks, k) - 1, 0), len(ks) - 2)
            w = (k - ks[i]) / (ks[i + 1] - ks[i])
        a = (1 - w) * self.a[i] + (w * self.a[i + 1] if w else 0.0)
        b = (1 - w) * self.b[i] + (w * self.b[i + 1] if w else 0.0)
        return math.sqrt(max(a + b * x * x, 1e-30))


def fit(models, ys, xs, ks, n=120):
    best = None
    for ix in range(n + 1):
        x = xs[0] + (xs[-1] - xs[0]) * ix / n
        for ik in range(n + 1 if len(ks) > 1 else 1):
            k = ks[0] + (ks[-1] - ks[0]) * ik / n
            o = sum((math.log(m.R(x, k)) - math.log(y)) ** 2 for m, y in zip(models, ys))
            if best is None or o < best[0]:
                best = (o, x, k)
    return best


def q(v, p):
    v = sorted(v)
    return v[min(int(p * len(v)), len(v) - 1)]


def run_fit(argv):
    opt, entries, i = {"x": None, "k": None, "boot": "200"}, [], 0
    while i < len(argv):
        if argv[i].startswith("--"):
            opt[argv[i][2:]] = argv[i + 1]
            i += 2
        else:
            entries.append(argv[i].split("::"))
            i += 1
    xkey, kkey = opt["x"], opt["k"]
    data = load(entries, xkey, kkey)
    ys = [float(e[2]) for e in entries]
    xs = sorted({x for (x, _) in data[0]})
    ks = sorted({k for (_, k) in data[0]})
    models = [Model(d, xs, ks) for d in data]
    o, x0, k0 = fit(models, ys, xs, ks)
    runs = sorted(next(iter(data[0].values())).keys())
    print(f"x: {xkey} {xs}" + (f"\nk: {kkey} {ks}" if kkey else "") + f"\n{len(runs)} runs per point; "
          f"model R^2 = a + b x^2 within {100 * max(m.dev for m in models):.0f} % of every point")
    print(f"fit: {xkey} = {x0:.4g}" + (f", {kkey} = {k0:.4g}" if kkey else "") +
          f"; sum of squared log residuals {o:.3f} over {len(ys)} entries")
    print(f"  {'entry':28s} {'paper':>8s} {'fit':>8s} {'ratio':>6s}")
    for (_, lab, _), m, y in zip(entries, models, ys):
        print(f"  {lab:28s} {y:8.4f} {m.R(x0, k0):8.4f} {m.R(x0, k0) / y:6.2f}")
    rng = random.Random(7)
    bx, bk = [], []
    for _ in range(int(opt["boot"])):
        pick = [rng.choice(runs) for _ in runs]
        _, x, k = fit([Model(d, xs, ks, pick) for d in data], ys, xs, ks, 60)
        bx.append(x)
        bk.append(k)
    print(f"(1) bootstrap over runs ({opt['boot']}): {xkey} 16-84 % [{q(bx, 1 / 6):.4g}, {q(bx, 5 / 6):.4g}]" +
          (f", {kkey} [{q(bk, 1 / 6):.4g}, {q(bk, 5 / 6):.4g}]" if kkey else ""))
    xn = min(xs, key=lambda v: abs(v - x0))
    kn = min(ks, key=lambda v: abs(v - k0))
    sx, sk = [], []
    for j in runs:
        _, x, k = fit(models, [max(d[(xn, kn)][j], 1e-5) for d in data], xs, ks, 60)
        sx.append(x)
        sk.append(k)
    print(f"(2) one trial per figure ({len(runs)} synthetic tables at the grid point {xn}" + (f", {kn}" if kkey else "") +
          f"): {xkey} median {q(sx, 0.5):.4g}, 16-84 % [{q(sx, 1 / 6):.4g}, {q(sx, 5 / 6):.4g}]" +
          (f"; {kkey} median {q(sk, 0.5):.4g}, [{q(sk, 1 / 6):.4g}, {q(sk, 5 / 6):.4g}]" if kkey else ""))


PAPER4 = {5: 0.018, 10: 0.0045, 20: 0.0033}
PAPER5 = {2: 0.0193, 4: 0.0168, 6: 0.0036}


def study_rates(paths):
    """RMS `paper` rate per variant label over the runs.csv files."""
    v = defaultdict(list)
    for path in paths:
        for r in csv.DictReader(open(path)):
            if r["filter"] == "paper":
                v[r["variant"]].append(float(r["divergence_rate_deg_s"]))
    return {k: rms(x) for k, x in v.items()}


def check(paths):
    R, bad = study_rates(paths), []

    def get(label):
        if label not in R:
            sys.exit(f"check: no variant '{label}' in {paths}")
        return R[label]

    def claim(ok, text):
        print(("ok   " if ok else "FAIL ") + text)
        if not ok:
            bad.append(text)

    t4 = lambda src, T: get(f"{src} occlusion.accumulate_s={T}")
    fit4 = [t4("Table 4 fit, rate-proportional 0.13 %", T) for T in (5, 10, 20)]
    claim(all(0.5 < r / PAPER4[T] < 2 for r, T in zip(fit4, (5, 10, 20))),
          "Table 4 fit within 2x of the published Table 4: " + " ".join(f"{r:.4f}" for r in fit4))
    claim(fit4[0] > fit4[1] > fit4[2], "Table 4 fit in the published order 5 s > 10 s > 20 s")
    claim(t4("today's defaults", 5) > 2 * PAPER4[5], "today's defaults more than 2x the paper after 5 s: %.4f" % t4("today's defaults", 5))
    # Section 1: a rate-proportional error is absorbed as beta(T) ~ 1/T^2: the systematic parts
    # after 5 and 10 s are in the ratio (beta(5)/beta(10))^2 = 15.6 (sampled at 20 Hz).
    want = (beta(5, 5, 0.05) / beta(10, 5, 0.05)) ** 2
    for src in ("gyro scale 1 %", "gyro misalignment 6 mrad", "calibration estimated"):
        ratio = (t4(src, 5) ** 2 - t4("none", 5) ** 2) / (t4(src, 10) ** 2 - t4("none", 10) ** 2)
        claim(want / 2 < ratio < want * 2, f"{src}: systematic part falls as 1/T^2 ({ratio:.1f}, derivation {want:.1f})")
    fit5 = [get(f"Tables 4+5 fit OTS motion noise 0.0875 per deg/s, period {P} s") for P in (2, 4, 6)]
    claim(fit5[0] > fit5[1] > fit5[2], "OTS motion noise fit in the published order 2 s > 4 s > 6 s: " +
          " ".join(f"{r:.4f}" for r in fit5))
    t4fit5 = [get(f"Table 4 fit rate-proportional 0.13 %, period {P} s") for P in (2, 4)]
    claim(all(r < PAPER5[P] / 2 for r, P in zip(t4fit5, (2, 4))),
          "Table 4's magnitudes leave Table 5 at 2 and 4 s more than 2x below the paper")
    for src in ("gyro scale 1 %", "gyro misalignment 6 mrad", "OTS latency 30 ms", "clock offset 10 ms"):
        claim(get(f"{src}, period 6 s") > get(f"{src}, period 2 s"), f"{src}: the slow period diverges faster")
    if bad:
        sys.exit(f"{len(bad)} claim(s) of docs/tables_revisited.md failed")


if __name__ == "__main__":
    if len(sys.argv) >= 2 and sys.argv[1] == "analytic":
        analytic()
    elif len(sys.argv) >= 3 and sys.argv[1] == "check":
        check(sys.argv[2:])
    elif len(sys.argv) >= 2 and sys.argv[1] == "fit":
        run_fit(sys.argv[2:])
    else:
        sys.exit(__doc__)
