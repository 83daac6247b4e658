#!/usr/bin/env python3
"""Exact stepping against a 40-digit solution: the catalogue's linear models without massless
coordinates (their first presets).

For each linear model, `biovib simulate --method exact` from a displaced start (the first
coordinate +1 mm, the last −1 mm, at rest) under a 1 mm sine on the first input is compared
with the solution of the same state equation x' = A x + G w(t), w = [u; u'; u''], computed by
mpmath at 40 digits from the entries of A and G that `biovib linearize` prints (shortest
round-trip decimals, so the same f64 values):

    x(t) = e^{A t} (x0 − x_p(0)) + x_p(t),   x_p(t) = Re(X e^{iωt}),   (iωI − A) X = G ŵ,

at 20 evenly spaced output times. The error is reported relative to the largest |q| and the
largest |q'| of the reference, separately. Exit status 1 if any q is off by more than 1e-12 or
any q' by more than 1e-11 (q' of the ISO body is 1.9e-12 off over 10 s). The reference leaves
out a constant load: the script checks that each model, at rest at its linearisation's zero
state without input, stays there, and that the run's columns are the state's.
Needs mpmath (pip install mpmath) and the release binary (cargo build --release).

    python3 tests/reference/exact_reference.py [--biovib PATH] [--t-end 2] [--dt-out 1e-3]
"""
import argparse, csv, io, json, math, subprocess, sys
from pathlib import Path

import mpmath as mp

REPO = Path(__file__).resolve().parents[2]  # the script lives in REPO/tests/reference/

MODELS = [("hand-arm-8dof", 100.0), ("hand-arm-3dof-suggs-mishoe", 50.0), ("body-4dof-iso", 5.0),
          ("body-7dof-patil", 5.0), ("body-7dof-goel", 5.0)]


def check(binary, model, f_hz, t_end, dt_out, amplitude=1e-3):
    mp.mp.dps = 40
    lin = json.loads(subprocess.check_output([binary, "linearize", model]))
    if any(v != 0 for v in lin["q"] + lin["qd"]):
        sys.exit(f"{model}: linearised about a nonzero state, which the reference leaves out")
    rest = subprocess.check_output([binary, "simulate", model, "--method", "exact", "--t-end",
                                    "0.01", "--dt-out", "0.005", "--format", "csv"])
    if any(float(x) != 0 for r in list(csv.reader(io.StringIO(rest.decode())))[1:] for x in r[1:]):
        sys.exit(f"{model}: moves from rest without input (a constant load the reference lacks)")
    a, g = mp.matrix(lin["matrices"]["A"]), mp.matrix(lin["matrices"]["B"])
    n2 = a.rows
    n, nu = n2 // 2, g.cols // 3
    q0 = [0.0] * n
    q0[0], q0[-1] = 1e-3, -1e-3
    out = subprocess.check_output([
        binary, "simulate", model, "--method", "exact", "--t-end", str(t_end),
        "--dt-out", str(dt_out), "--q0", ",".join(repr(v) for v in q0),
        "--qd0", ",".join("0" for _ in q0), "--format", "csv",
        "--excitation", f"{lin['inputs'][0]}=sine:amplitude={amplitude},frequency={f_hz}"])
    rows = list(csv.DictReader(io.StringIO(out.decode())))
    columns = list(rows[0].keys())[1:1 + n2]
    if columns != lin["state_space"]["state"]:
        sys.exit(f"{model}: columns {columns} are not the state {lin['state_space']['state']}")
    # The program's own ω and output times, as f64 (2πf rounded, t as printed): the reference
    # then solves exactly the equation the program steps.
    w = mp.mpf(math.tau * f_hz)
    # u = A sin(ωt) = Re(û e^{iωt}) with û = −iA; w = [u, u', u''] on the first input.
    uhat = mp.mpc(0, -amplitude)
    what = [uhat, mp.mpc(0, 1) * w * uhat, -(w ** 2) * uhat]
    gw = mp.matrix([sum(g[i, d * nu] * what[d] for d in range(3)) for i in range(n2)])
    x_hat = mp.lu_solve(mp.mpc(0, 1) * w * mp.eye(n2) - a, gw)

    def particular(t):
        return mp.matrix([mp.re(x_hat[i] * mp.exp(mp.mpc(0, 1) * w * t)) for i in range(n2)])

    start = mp.matrix([mp.mpf(v) for v in q0] + [0] * n) - particular(0)
    err, big = [0.0, 0.0], [0.0, 0.0]
    for k in range(1, 21):
        row = rows[round(k * (len(rows) - 1) / 20)]
        t = mp.mpf(float(row["t"]))
        x = mp.expm(a * t) * start + particular(t)
        for i, c in enumerate(columns):
            part = 0 if i < n else 1
            got = float(row[c])
            if not math.isfinite(got):
                sys.exit(f"{model}: {c} = {got} at t = {row['t']}")
            err[part] = max(err[part], abs(float(x[i]) - got))
            big[part] = max(big[part], abs(float(x[i])))
    return err[0] / big[0], err[1] / big[1]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--biovib", default=str(REPO / "target/release/biovib"))
    ap.add_argument("--t-end", type=float, default=2.0)
    ap.add_argument("--dt-out", type=float, default=1e-3)
    args = ap.parse_args()
    worst_q, worst_qd = 0.0, 0.0
    print(f"exact stepping over {args.t_end} s every {args.dt_out} s against 40 digits:")
    for model, f in MODELS:
        q, qd = check(args.biovib, model, f, args.t_end, args.dt_out)
        worst_q, worst_qd = max(worst_q, q), max(worst_qd, qd)
        print(f"  {model:28} {f:6.1f} Hz   q {q:.1e}   q' {qd:.1e}  (of the largest)")
    sys.exit(0 if worst_q <= 1e-12 and worst_qd <= 1e-11 else 1)


if __name__ == "__main__":
    main()
