#!/usr/bin/env python3
"""Peer comparison for biovib's criterion benchmarks: the same models through SymPy, SciPy, NumPy.

  a. SymPy derivation of the N-link pendulum chain (tests/common/chain8.rs, N = 2, 4, 8, 16),
     sympy.cse of M (upper triangle) and f, C code compiled by gcc, ns per evaluation from a
     C-side clock_gettime loop (benches/derivation.rs, benches/constrained.rs);
  b. scipy.linalg.eigh(K, M) of hand-arm-8dof (benches/modes.rs, "eigen (undamped)");
  c. 1000-point FRF of hand-arm-8dof, 1..1000 Hz log-spaced (benches/response.rs, "direct");
  d. solve_ivp RK45 / DOP853, 10 s under a 100 Hz, 1 mm sine (benches/response.rs).

Every figure is measured on the run; each result is also checked against the biovib binary
(`eval`, `modes`, `frf`, `simulate --method exact`). Optional: nothing in the Rust tests needs it.
With --criterion the script then runs the matching criterion benchmarks (`cargo bench`) in the
same session and prints biovib's figure and the ratio beside each peer's.
It first times the chains' C and biovib's scalar call in turn in one process (`cargo bench
--bench eom` with BIOVIB_PEER_EOM, see benches/eom.rs): those are the ratios to quote.
Usage: python3 benches/peers/peers.py [--biovib PATH] [--max-links 16] [--criterion [--native]] [--json OUT]
"""
import argparse, ctypes, json, os, platform, statistics, subprocess, sys, tempfile, time, timeit
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]  # the script lives in REPO/benches/peers/
NEEDED = ("sympy", "scipy", "numpy")


def ensure_deps():
    """Import sympy/scipy/numpy; if missing, pip-install into a venv under the temp dir
    (re-executing this script there), else into the user site. Exit 2 if neither works."""
    import importlib.util
    missing = [m for m in NEEDED if importlib.util.find_spec(m) is None]
    if not missing:
        return
    venv = Path(tempfile.gettempdir()) / "biovib-peers-venv"
    py = venv / "bin" / "python"
    if os.environ.get("BIOVIB_PEERS_VENV") != "1":
        try:
            if not py.exists():
                subprocess.run([sys.executable, "-m", "venv", "--system-site-packages", str(venv)],
                               check=True)
            subprocess.run([str(py), "-m", "pip", "install", "--quiet", *NEEDED], check=True)
            os.environ["BIOVIB_PEERS_VENV"] = "1"
            os.execv(str(py), [str(py), *sys.argv])
        except (subprocess.CalledProcessError, OSError) as e:
            print(f"peers: venv install failed ({e}); trying the user site", file=sys.stderr)
    try:
        subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--user", *NEEDED],
                       check=True)
        import site; sys.path.append(site.getusersitepackages())
        importlib.invalidate_caches()
    except (subprocess.CalledProcessError, OSError) as e:
        sys.exit(f"peers: could not install {missing} ({e}); install them with pip and rerun")


def run(cmd):
    return subprocess.run(cmd, check=True, capture_output=True, text=True).stdout


def biovib_json(binary, *args):
    return json.loads(run([binary, *args, "--format", "json"]))


# ---------------------------------------------------------------- a. chain: SymPy -> CSE -> C
PAR = dict(m=1.0, l=0.3, k=10.0, c=0.5, g=9.81)


def derive_chain(sp, n):
    """M(q) and f(q, q̇) with M q̈ = f, by Lagrange's equations (exactly tests/common/chain8.rs).
    Symbols are named as the C code reads them: p = [m_0.., l_0.., k_0.., c_0.., g]."""
    p = [sp.Symbol(f"p[{i}]") for i in range(4 * n + 1)]
    m, l, k, c, g = p[0:n], p[n:2 * n], p[2 * n:3 * n], p[3 * n:4 * n], p[4 * n]
    q = [sp.Symbol(f"q[{i}]") for i in range(n)]
    qd = [sp.Symbol(f"qd[{i}]") for i in range(n)]
    T = V = D = vx = vy = h = 0
    for i in range(n):
        vx += l[i] * sp.cos(q[i]) * qd[i]
        vy += l[i] * sp.sin(q[i]) * qd[i]
        T += sp.Rational(1, 2) * m[i] * (vx**2 + vy**2)
        h -= l[i] * sp.cos(q[i])
        rel, reld = (q[0], qd[0]) if i == 0 else (q[i] - q[i - 1], qd[i] - qd[i - 1])
        V += m[i] * g * h + sp.Rational(1, 2) * k[i] * rel**2
        D += sp.Rational(1, 2) * c[i] * reld**2
    # d/dt ∂T/∂q̇_i = Σ_j M_ij q̈_j + Σ_j ∂²T/∂q̇_i∂q_j q̇_j, so
    # f_i = ∂T/∂q_i − Σ_j ∂(∂T/∂q̇_i)/∂q_j q̇_j − ∂V/∂q_i − ∂D/∂q̇_i.
    mom = [sp.diff(T, v) for v in qd]
    M = [[sp.diff(mom[i], qd[j]) for j in range(n)] for i in range(n)]
    f = [sp.diff(T, q[i]) - sum(sp.diff(mom[i], q[j]) * qd[j] for j in range(n))
         - sp.diff(V, q[i]) - sp.diff(D, qd[i]) for i in range(n)]
    return M, f


HARNESS = r"""
#include <time.h>
void eom(const double *p, const double *q, const double *qd, double *m, double *f);
/* ns per eom() call over reps passes through ns states; a separate translation unit (no LTO),
   so gcc cannot inline eom or hoist its parameter-only subexpressions out of the loop. */
double eom_bench(long reps, int ns, int n, const double *p, const double *qs, const double *qds,
                 double *m, double *f, double *sink) {
  struct timespec a, b; double acc = 0;
  clock_gettime(CLOCK_MONOTONIC, &a);
  for (long r = 0; r < reps; r++)
    for (int s = 0; s < ns; s++) { eom(p, qs + s * n, qds + s * n, m, f); acc += m[1] + f[n - 1]; }
  clock_gettime(CLOCK_MONOTONIC, &b);
  *sink = acc;
  return ((b.tv_sec - a.tv_sec) * 1e9 + (b.tv_nsec - a.tv_nsec)) / ((double)reps * ns);
}
"""


def chain_case(sp, np, n, work, binary, repeats):
    sp.core.cache.clear_cache()  # no help from the previous N's cached derivatives
    t0 = time.perf_counter(); M, f = derive_chain(sp, n); t_derive = time.perf_counter() - t0
    outs = [M[i][j] for i in range(n) for j in range(i, n)] + f
    t0 = time.perf_counter(); subs, red = sp.cse(outs); t_cse = time.perf_counter() - t0
    ops = sum(sp.count_ops(e) for _, e in subs) + sum(sp.count_ops(e) for e in red)
    nm = n * (n + 1) // 2
    body = [f"  const double {s} = {sp.ccode(e)};" for s, e in subs]
    body += [f"  m[{i}] = {sp.ccode(e)};" for i, e in enumerate(red[:nm])]
    body += [f"  f[{i}] = {sp.ccode(e)};" for i, e in enumerate(red[nm:])]
    src = work / f"eom{n}.c"; so = work / f"libeom{n}.so"
    src.write_text("#include <math.h>\nvoid eom(const double *p, const double *q, const double *qd,"
                   " double *m, double *f) {\n" + "\n".join(body) + "\n}\n")
    (work / "harness.c").write_text(HARNESS)
    t0 = time.perf_counter()
    run(["gcc", "-O3", "-march=native", "-shared", "-fPIC", str(src), str(work / "harness.c"),
         "-o", str(so), "-lm"])
    t_gcc = time.perf_counter() - t0
    # The same C for baseline x86-64 (SSE2, as `cargo build` targets by default): the
    # like-for-like peer of biovib's default build.
    (work / "baseline").mkdir(exist_ok=True)
    run(["gcc", "-O3", "-march=x86-64", "-mtune=generic", "-shared", "-fPIC", str(src), str(work / "harness.c"),
         "-o", str(work / "baseline" / f"libeom{n}.so"), "-lm"])
    lib = ctypes.CDLL(str(so)); dp = ctypes.POINTER(ctypes.c_double)
    lib.eom_bench.restype = ctypes.c_double
    lib.eom_bench.argtypes = [ctypes.c_long, ctypes.c_int, ctypes.c_int] + [dp] * 6
    ptr = lambda a: a.ctypes.data_as(dp)
    p = np.array([PAR["m"]] * n + [PAR["l"]] * n + [PAR["k"]] * n + [PAR["c"]] * n + [PAR["g"]])
    # 16 fixed states, the formula of benches/constrained.rs: θ_i = 0.3 sin(i+s), θ̇_i = 0.8 cos(2i+s)
    S = 16; i_, s_ = np.meshgrid(np.arange(n), np.arange(S))
    qs = np.ascontiguousarray(0.3 * np.sin(i_ + s_)); qds = np.ascontiguousarray(0.8 * np.cos(2 * i_ + s_))
    m_out, f_out, sink = np.zeros(nm), np.zeros(n), np.zeros(1)
    bench = lambda reps: lib.eom_bench(reps, S, n, ptr(p), ptr(qs), ptr(qds), ptr(m_out), ptr(f_out), ptr(sink))
    reps = 1
    while reps * S * bench(reps) < 2e8:  # calibrate: each repeat lasts >= 0.2 s
        reps *= 2
    ns = statistics.median(bench(reps) for _ in range(repeats))
    # check: the same state through the project's own engine (`biovib eval` on a model file)
    lib.eom(ptr(p), ptr(qs[3]), ptr(qds[3]), ptr(m_out), ptr(f_out))
    # the module inside `pendulum_chain!`'s rule, its fragments filled in, as a model file
    model = (REPO / "tests/common/chain8.rs").read_text()
    model = model[model.index("pub mod $name"):model.index("// end of the chain module")]
    model = model.replace("$name", f"chain{n}").replace("$links", str(n))
    model = model.rstrip()[:-1] + ("    #[preset]\n    pub fn bench() -> Params {\n        Params { "
        + ", ".join(f"{a}: [{PAR[a]}; LINKS]" for a in "mlkc") + f", g: {PAR['g']} }}\n    }}\n}}\n")
    (work / f"chain{n}.rs").write_text(model)
    ev = biovib_json(binary, "eval", str(work / f"chain{n}.rs"), "--q", ",".join(repr(float(x)) for x in qs[3]),
                     "--qd", ",".join(repr(float(x)) for x in qds[3]))
    Mb = np.array(ev["mass_matrix"]); Mu = Mb[np.triu_indices(n)]
    err = max(np.max(np.abs(m_out - Mu)) / np.max(np.abs(Mu)),
              np.max(np.abs(f_out - ev["forcing"])) / np.max(np.abs(ev["forcing"])))
    return dict(links=n, derive_s=t_derive, cse_s=t_cse, cse_subexpressions=len(subs), cse_ops=ops,
                gcc_s=t_gcc, eval_ns=ns, eval_reps=reps * S, max_rel_diff_vs_biovib_eval=float(err))


# ---------------------------------------------------------------- b-d. hand-arm-8dof, linear
def linear_cases(np, scipy, binary, repeats):
    from scipy.linalg import eigh
    from scipy.integrate import solve_ivp
    lin = biovib_json(binary, "linearize", "hand-arm-8dof")
    X = {k: np.array(v, dtype=float) for k, v in lin["matrices"].items()}
    M, C, K = X["M"], X["C"], X["K"]
    bu, bud, budd = X["B_u"][:, 0], X["B_ud"][:, 0], X["B_udd"][:, 0]  # input 0 ("u")
    n = M.shape[0]; out = {}
    # Convention M q̈ + C q̇ + K q = B_u u + B_u̇ u̇ + B_ü ü: rebuild A, B and compare with the JSON's.
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    B = np.vstack([np.zeros((n, 3)), Minv @ np.column_stack([bu, bud, budd])])
    out["sign_convention_max_rel_diff_A_B"] = float(max(np.abs(A - X["A"]).max() / np.abs(X["A"]).max(),
                                                        np.abs(B - X["B"]).max() / np.abs(X["B"]).max()))

    def best_us(fn):  # timeit, best of `repeats`, µs per call
        num = timeit.Timer(fn).autorange()[0]
        return min(timeit.repeat(fn, number=num, repeat=repeats)) / num * 1e6
    out["eigh_us"] = best_us(lambda: eigh(K, M))
    fhz = np.sqrt(eigh(K, M, eigvals_only=True)) / (2 * np.pi)
    ref = biovib_json(binary, "modes", "hand-arm-8dof")["freq_hz"]
    out["eigh_max_rel_diff_vs_biovib_modes"] = float(np.max(np.abs(fhz - ref) / np.array(ref)))

    # c. FRF: (K − ω²M + iωC) X = B_u + iω B_u̇ − ω² B_ü for a unit u, 1000 log-spaced points.
    w = 2 * np.pi * np.logspace(0, 3, 1000)

    def frf_loop():
        return np.array([np.linalg.solve(K - wk**2 * M + 1j * wk * C, bu + 1j * wk * bud - wk**2 * budd)
                         for wk in w])

    def frf_batched():
        Z = K[None] - (w**2)[:, None, None] * M[None] + 1j * w[:, None, None] * C[None]
        r = bu[None] + 1j * w[:, None] * bud[None] - (w**2)[:, None] * budd[None]
        return np.linalg.solve(Z, r[..., None])[..., 0]
    out["frf_loop_us"] = best_us(frf_loop)
    out["frf_batched_us"] = best_us(frf_batched)
    Xl, Xb = frf_loop(), frf_batched()
    ref = biovib_json(binary, "frf", "hand-arm-8dof", "--output", "transmissibility:x_5", "--from", "1",
                      "--to", "1000", "--points", "1000", "--log")
    T5 = np.array(ref["re"]) + 1j * np.array(ref["im"])
    out["frf_max_rel_diff_vs_biovib_frf"] = float(np.max(np.abs(Xl[:, 5] - T5) / np.abs(T5)))
    out["frf_loop_vs_batched_max_rel_diff"] = float(np.max(np.abs(Xl - Xb) / np.abs(Xl)))

    # d. 10 s from rest under u = A sin(2π·100 t), with u̇ and ü, as benches/response.rs.
    amp, om = 1e-3, 2 * np.pi * 100.0

    def rhs(t, y):
        s, c = np.sin(om * t), np.cos(om * t)
        return A @ y + B @ np.array([amp * s, amp * om * c, -amp * om * om * s])
    ex = biovib_json(binary, "simulate", "hand-arm-8dof", "--excitation",
                     "u=sine:amplitude=1e-3,frequency=100", "--t-end", "10", "--dt-out", "5",
                     "--method", "exact")
    q_exact = np.array([ex["columns"][f"x_{i}"][-1] for i in range(n)])
    for method in ("RK45", "DOP853"):
        times = []
        for _ in range(max(1, repeats // 3)):
            t0 = time.perf_counter()
            sol = solve_ivp(rhs, (0.0, 10.0), np.zeros(2 * n), method=method, rtol=1e-8, atol=1e-10)
            times.append(time.perf_counter() - t0)
        out[f"ode_{method}"] = dict(wall_s=min(times), runs=len(times), nfev=int(sol.nfev),
                                    steps=int(sol.t.size - 1), success=bool(sol.success),
                                    q10_max_rel_diff_vs_biovib_exact=float(
                                        np.abs(sol.y[:n, -1] - q_exact).max() / np.abs(q_exact).max()))
    return out


def machine(np, scipy, sp):
    info = Path("/proc/cpuinfo").read_text().splitlines() if Path("/proc/cpuinfo").exists() else []
    cpu = next((l.split(":", 1)[1].strip() for l in info if l.startswith("model name")), platform.processor())
    return dict(platform=platform.platform(), cpu=cpu, cores=os.cpu_count(), python=platform.python_version(),
                numpy=np.__version__, scipy=scipy.__version__, sympy=sp.__version__,
                gcc=run(["gcc", "--version"]).splitlines()[0])


# ---------------------------------------------------------------- criterion, in the same run
# (bench target, criterion filter, directory under target/criterion, divisor to one call)
CRITERION = {
    "chain": lambda n: ("eom", f"{n}-link chain", f"equations of motion, per state/{n}-link chain, M and f", 16),
    "chain_batched": lambda n: ("eom", f"{n}-link chain",
                                f"equations of motion, per state/{n}-link chain, M and f, batched", 16),
    "eigh": ("modes", "eigen", "hand-arm-8dof modes/eigen (static sizes)", 1),
    "frf": ("response", "FRF", "response/hand-arm-8dof FRF, 1000 frequencies (modal)", 1),
    "frf_direct": ("response", "FRF", "response/hand-arm-8dof FRF, 1000 frequencies (direct)", 1),
    "exact": ("response", "streamed", "response/hand-arm-8dof 10 s at 100 Hz, Exact, streamed every 0.001 s", 1),
    "tsit45": ("response", "streamed", "response/hand-arm-8dof 10 s at 100 Hz, Tsit45, streamed every 0.001 s", 1),
}


def criterion_ns(keys):
    """Runs each needed `cargo bench` once and returns the median ns per call of each key."""
    runs = {}
    for bench, filt, _, _ in keys.values():
        runs.setdefault(bench, set()).add(filt)
    for bench, filters in runs.items():
        for filt in sorted(filters):
            print(f"cargo bench --bench {bench} -- '{filt}' ...", flush=True)
            subprocess.run(["cargo", "bench", "--bench", bench, "--", "--warm-up-time", "1",
                            "--measurement-time", "3", filt], cwd=REPO, check=True,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = {}
    for key, (_, _, path, per) in keys.items():
        est = json.loads((REPO / "target/criterion" / path / "new/estimates.json").read_text())
        out[key] = est["median"]["point_estimate"] / per
    return out


def interleaved_vs_c(lib_dir, native):
    """`cargo bench --bench eom` with the compiled C beside it: each chain's scalar call and its C
    timed in turn in one process (benches/eom.rs), the ratio that the machine's drift cannot tilt.
    Three pairings: biovib's default build (baseline x86-64) against the C built for the machine
    (`-march=native`, the comparison the performance targets name) and against the C built for baseline x86-64,
    and with `native` both built for the machine (`-C target-cpu=native`, in a build directory
    of its own so that the default one is not rebuilt)."""
    runs = [("biovib baseline x86-64, C -march=native", lib_dir, {}),
            ("biovib baseline x86-64, C baseline x86-64", Path(lib_dir) / "baseline", {})]
    if native:
        runs.append(("biovib -C target-cpu=native, C -march=native", lib_dir,
                     dict(RUSTFLAGS="-C target-cpu=native",
                          CARGO_TARGET_DIR=str(REPO / "target" / "native"))))
    # The labels name the build: flags from the environment would change it.
    plain = {k: v for k, v in os.environ.items() if k not in ("RUSTFLAGS", "CARGO_ENCODED_RUSTFLAGS")}
    lines = []
    for label, libs, extra in runs:
        print(f"cargo bench --bench eom, interleaved with the C ({label}) ...", flush=True)
        out = subprocess.run(["cargo", "bench", "--bench", "eom", "--", "nomatch"], cwd=REPO,
                             check=True, capture_output=True, text=True,
                             env=dict(plain, BIOVIB_PEER_EOM=str(libs), **extra))
        lines.append(f"{label}:")
        lines += ["  " + l for l in out.stderr.splitlines() if "SymPy-C" in l or "C against biovib" in l]
    return lines


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--biovib", default=str(REPO / "target/release/biovib"), help="the release binary")
    ap.add_argument("--max-links", type=int, default=16, help="largest chain (of 2, 4, 8, 16)")
    ap.add_argument("--repeats", type=int, default=7, help="timing repeats (median for C, best otherwise)")
    ap.add_argument("--json", metavar="OUT", help="write every figure to this JSON file")
    ap.add_argument("--criterion", action="store_true",
                    help="also run the matching criterion benchmarks and print the ratios")
    ap.add_argument("--native", action="store_true",
                    help="with --criterion, also time biovib built for this machine against the C "
                         "(a second release build of the benchmark, several minutes)")
    args = ap.parse_args()
    if args.native and not args.criterion:
        ap.error("--native needs --criterion (it adds a run of the interleaved comparison)")
    binary = str(Path(args.biovib).resolve())
    if not os.access(binary, os.X_OK):
        sys.exit(f"peers: no biovib binary at {binary}: build it with cargo build --release (or pass --biovib PATH)")
    if subprocess.run(["gcc", "--version"], capture_output=True).returncode != 0:
        sys.exit("peers: gcc not found (apt-get install gcc)")
    ensure_deps()
    import numpy as np, scipy, sympy as sp
    res = dict(machine=machine(np, scipy, sp), chain_params=PAR, chain=[])
    print("machine: " + "; ".join(f"{k} {v}" for k, v in res["machine"].items()), flush=True)
    print(f"chain parameters: m_i = {PAR['m']} kg, l_i = {PAR['l']} m, k_i = {PAR['k']} N·m/rad, "
          f"c_i = {PAR['c']} N·m·s/rad, g = {PAR['g']} m/s²; 16 states as benches/constrained.rs\n")
    print(f"{'links':>5} {'SymPy derive s':>14} {'cse s':>8} {'subexpr':>8} {'ops':>6} {'gcc s':>6} "
          f"{'C M+f ns/eval':>14} {'vs biovib eval':>15}", flush=True)
    with tempfile.TemporaryDirectory(prefix="biovib-peers-") as tmp:
        for n in [x for x in (2, 4, 8, 16) if x <= args.max_links]:
            r = chain_case(sp, np, n, Path(tmp), binary, args.repeats); res["chain"].append(r)
            print(f"{n:5d} {r['derive_s']:14.3f} {r['cse_s']:8.3f} {r['cse_subexpressions']:8d} "
                  f"{r['cse_ops']:6d} {r['gcc_s']:6.2f} {r['eval_ns']:14.1f} "
                  f"{r['max_rel_diff_vs_biovib_eval']:15.1e}", flush=True)
        if args.criterion:
            res["chain_interleaved_vs_c"] = interleaved_vs_c(tmp, args.native)
    lin = linear_cases(np, scipy, binary, args.repeats); res["hand_arm_8dof"] = lin
    print(f"\nhand-arm-8dof (biovib linearize; A, B rebuilt from M, C, K, B_u.. differ from the JSON's by "
          f"{lin['sign_convention_max_rel_diff_A_B']:.1e}, relative)")
    rows = [("scipy.linalg.eigh(K, M)", f"{lin['eigh_us']:.1f} µs", lin["eigh_max_rel_diff_vs_biovib_modes"], "modes"),
            ("FRF 1000 pts, numpy.linalg.solve loop", f"{lin['frf_loop_us'] / 1e3:.2f} ms",
             lin["frf_max_rel_diff_vs_biovib_frf"], "frf x_5"),
            ("FRF 1000 pts, batched (1000,8,8) solve", f"{lin['frf_batched_us'] / 1e3:.2f} ms",
             lin["frf_loop_vs_batched_max_rel_diff"], "the loop")]
    for m in ("RK45", "DOP853"):
        o = lin[f"ode_{m}"]
        rows.append((f"solve_ivp {m} 10 s, 100 Hz ({o['nfev']} rhs, {o['steps']} steps)",
                     f"{o['wall_s']:.2f} s", o["q10_max_rel_diff_vs_biovib_exact"], "simulate exact"))
    print(f"{'case':<56} {'time':>10}  rel. diff vs biovib")
    for name, t, d, what in rows:
        print(f"{name:<56} {t:>10}  {d:.1e} ({what})")
    print("(eigh, FRF: best of repeats via timeit; ODE: rtol 1e-8, atol 1e-10, best of runs; "
          "C: median ns per call of a C-side clock_gettime loop)")
    if args.criterion:
        keys = {f"chain{r['links']}": CRITERION["chain"](r["links"]) for r in res["chain"]}
        keys.update({f"chain_batched{r['links']}": CRITERION["chain_batched"](r["links"]) for r in res["chain"]})
        keys.update({k: v for k, v in CRITERION.items() if not k.startswith("chain")})
        ns = criterion_ns(keys)
        res["criterion_ns"] = ns
        print("\nbiovib against the C, timed in turn in one process (the figures to trust):")
        for line in res["chain_interleaved_vs_c"]:
            print("  " + line)
        print("\nbiovib (criterion medians, this run) beside the peers; ratio = biovib / peer")
        for r in res["chain"]:
            b, w = ns[f"chain{r['links']}"], ns[f"chain_batched{r['links']}"]
            print(f"  {r['links']:2d}-link chain M+f: {b:9.1f} ns vs C {r['eval_ns']:9.1f} ns   ratio {b / r['eval_ns']:.2f}"
                  f"   (batched {w:8.1f} ns, ratio {w / r['eval_ns']:.2f})")
        pairs = [("hand-arm-8dof modes (static sizes) vs eigh", ns["eigh"] / 1e3, lin["eigh_us"], "µs"),
                 ("FRF 1000 pts, modal vs numpy loop", ns["frf"] / 1e6, lin["frf_loop_us"] / 1e3, "ms"),
                 ("FRF 1000 pts, direct vs numpy loop", ns["frf_direct"] / 1e6, lin["frf_loop_us"] / 1e3, "ms"),
                 ("10 s exact stepping vs RK45", ns["exact"] / 1e9, lin["ode_RK45"]["wall_s"], "s"),
                 ("10 s Tsit45 vs RK45", ns["tsit45"] / 1e9, lin["ode_RK45"]["wall_s"], "s")]
        for name, b, p, unit in pairs:
            print(f"  {name:<44} {b:10.4g} {unit} vs {p:10.4g} {unit}   ratio {b / p:.3g}")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
        print(f"wrote {args.json}")


if __name__ == "__main__":
    main()
