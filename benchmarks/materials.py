"""Benchmark: automatic Prony fits side by side with pyvisco on pyvisco's own master curves.

Run from the repository root (pyvisco is the ``bench`` extra)::

    OPENBLAS_NUM_THREADS=1 PYTHONPATH=. python benchmarks/materials.py [--repeats 3]

The data: pyvisco's example master curves (tests/data/pyvisco/, BSD 3-Clause,
converted to this project's header): ``time_master.csv`` (relaxation E(t),
31 decades) and ``freq_master.csv`` (E', E'' over 26 decades).  pyvisco is run
as its verification notebooks run it: ``load.user_master``, ``prony.discretize``
(its default of about one relaxation time per decade), ``prony.fit``; then
(row "pyvisco"), and then ``opt.nprony`` (row "pyvisco+nprony": its
reduction of the number of terms, its own suggested count at its default
tolerance 1.5; the time includes the fit before it).  Ours: ``fit_prony(data)``
with ``arms="auto"``.

Then the WLF constants of pyvisco's example temperature sweeps (``time_raw.csv``,
21 temperatures): pyvisco's own shift routine and WLF fit (``master.get_aT``,
``shift.fit_WLF`` at its reference 3 C, the 2.51 C set rounded as it rounds), its
WLF fit of its published shift factors, and ours (``shift_factors``, ``fit_wlf`` at
2.51 C, errors widened by the WLF form's misfit; also moved to 3 C exactly:
``C2' = C2 + dT``, ``C1' = C1 C2/(C2 + dT)``).

Both are scored the same way: the RMS over the data points of
``ln(model) - ln(data)`` (for the frequency curve E' and E'' together), with
the model evaluated from each program's Prony terms by the same closed form
written here.  Times are medians of wall-clock over the repeats, in this
process (BLAS threads pinned by the environment variable above for both).
"""

from __future__ import annotations

import argparse
import io
import os
import statistics
import sys
import time
import warnings
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from ve_circuits.materials.data import read_material_data  # noqa: E402
from ve_circuits.materials.fit import fit_prony  # noqa: E402

DATA = ROOT / "tests" / "data" / "pyvisco"
PYVISCO_FILES = {"time": "time_master.csv", "freq": "freq_master.csv"}


def model_values(kind: str, x: np.ndarray, einf: float, moduli, times) -> list[np.ndarray]:
    """Prony closed forms: G(t), or E'(w) and E''(w) at w = x [rad/s]."""
    e, tau = np.asarray(moduli)[None, :], np.asarray(times)[None, :]
    if kind == "time":
        return [einf + (e * np.exp(-x[:, None] / tau)).sum(axis=1)]
    u = x[:, None] * tau
    return [einf + (e * u**2 / (1 + u**2)).sum(axis=1), (e * u / (1 + u**2)).sum(axis=1)]


def rms_log(kind: str, data, einf: float, moduli, times) -> float:
    values = model_values(kind, data.x, einf, moduli, times)
    targets = [data.y] if kind == "time" else [data.y, data.y2]
    r = np.concatenate([np.log(np.maximum(v, 1e-300)) - np.log(t)
                        for v, t in zip(values, targets, strict=True)])
    return float(np.sqrt(np.mean(r**2)))


def ours(kind: str, data) -> tuple[float, list[float], list[float], int, str]:
    fit = fit_prony(data)
    v = fit.values
    n = fit.arms
    key = "tau"
    moduli = [v[f"E{i}"] for i in range(1, n + 1)]
    times = [v[f"{key}{i}"] for i in range(1, n + 1)]
    capped = "capped" if any(note.startswith("Capped") for note in fit.notes) else ""
    return v.get("Einf", 0.0), moduli, times, n, capped


def theirs(kind: str, path: Path, *, reduce: bool) -> tuple[float, list[float], list[float],
                                                             int, str]:
    """pyvisco's fit (``reduce=False``) or its suggested fewer terms (``opt.nprony``)."""
    import pyvisco as visco

    sink = io.StringIO()
    with redirect_stdout(sink), redirect_stderr(sink), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        raw = visco.load.file(str(path))
        df_master, _units = visco.load.user_master(raw, kind, 0, "E")
        df_master = visco.master.smooth(df_master, 1)  # win=1: as its notebooks (no smoothing)
        df_dis = visco.prony.discretize(df_master)
        prony, _gmaxw = visco.prony.fit(df_dis, df_master, opt=False)
        if kind == "freq":  # the frequency fit's second, optimising pass, as pyvisco does
            prony, _gmaxw = visco.prony.fit(df_dis, df_master, opt=True)
        chosen = prony
        if reduce:
            dict_prony, n_opt, _err = visco.opt.nprony(df_master, prony, window="min",
                                                       opt=1.5)
            chosen = dict_prony[n_opt]
    terms = chosen["df_terms"]
    e0 = float(chosen["E_0"]) * 1e6  # MPa -> Pa (the file's unit)
    alpha = np.asarray(terms["alpha_i"], dtype=float)
    tau = np.asarray(terms["tau_i"], dtype=float)
    einf = e0 * (1 - alpha.sum())
    return einf, list(e0 * alpha), list(tau), len(tau), ""


def pyvisco_file(kind: str) -> Path:
    """pyvisco's own two-row header (name row, unit row), rebuilt from our copy."""
    path = DATA / PYVISCO_FILES[kind]
    rows = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    head = ("t,E_relax\ns,MPa\n" if kind == "time" else "f,E_stor,E_loss\nHz,MPa,MPa\n")
    out = Path(os.environ.get("TMPDIR", "/tmp")) / f"ve_bench_pyvisco_{kind}.csv"
    out.write_text(head + "\n".join(rows[1:]) + "\n")
    return out


def wlf_rows() -> list[tuple[str, float, float, float, str]]:
    """(who, T_ref, C1, C2, note) for pyvisco's time sweeps."""
    import pandas as pd
    import pyvisco as visco

    from ve_circuits.materials.tts import fit_wlf, read_sweeps, shift_factors

    path = DATA / "time_raw.csv"
    rows = [line for line in path.read_text().splitlines() if line and not line.startswith("#")]
    raw_path = Path(os.environ.get("TMPDIR", "/tmp")) / "ve_bench_pyvisco_time_raw.csv"
    raw_path.write_text("t,E_relax,T,Set\ns,MPa,C,-\n" + "\n".join(rows[1:]) + "\n")
    out = []
    sink = io.StringIO()
    with redirect_stdout(sink), redirect_stderr(sink), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        df_raw, _t, _u = visco.load.user_raw(visco.load.file(str(raw_path)), "time", "E")
        df_at, _ = visco.master.get_aT(df_raw, 3.0)
        _, c1, c2 = visco.shift.fit_WLF(3.0, df_at).values[0]
        out.append(("pyvisco get_aT + fit_WLF", 3.0, c1, c2,
                    f"{time.perf_counter() - t0:.2f} s"))
        pub = np.loadtxt(DATA / "time_raw_shift_factors.csv", delimiter=",", comments="#",
                         skiprows=4)
        _, c1, c2 = visco.shift.fit_WLF(3.0, pd.DataFrame({"T": pub[:, 0],
                                                           "log_aT": pub[:, 1]})).values[0]
        out.append(("pyvisco fit_WLF of its published factors", 3.0, c1, c2, ""))
    t0 = time.perf_counter()
    domain, sweeps = read_sweeps(path)
    ref = min((sw.temperature for sw in sweeps), key=lambda temp: abs(temp - 3.0))
    fit = fit_wlf(shift_factors(sweeps, reference=ref, domain=domain))
    (c1, c2), (e1, e2) = fit.values, fit.stderr
    out.append(("ve_circuits shift_factors + fit_wlf", ref, c1, c2,
                f"+- {e1:.2g}, +- {e2:.2g} (chi2/dof {fit.misfit:.3g}); "
                f"{time.perf_counter() - t0:.2f} s"))
    dt = 3.0 - ref
    out.append(("ve_circuits, moved to 3 C", 3.0, c1 * c2 / (c2 + dt), c2 + dt, ""))
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"{'curve':6s} {'program':15s} {'arms':>4s} {'RMS ln err':>10s} {'time [s]':>9s}")
    for kind in ("time", "freq"):
        data = read_material_data(DATA / PYVISCO_FILES[kind])
        for name, run in (("ve", lambda d=data, k=kind: ours(k, d)),
                          ("pyvisco", lambda k=kind: theirs(k, pyvisco_file(k), reduce=False)),
                          ("pyvisco+nprony",
                           lambda k=kind: theirs(k, pyvisco_file(k), reduce=True))):
            times, result = [], None
            for _ in range(args.repeats):
                t0 = time.perf_counter()
                result = run()
                times.append(time.perf_counter() - t0)
            einf, moduli, taus, n, note = result
            err = rms_log(kind, data, einf, moduli, taus)
            print(f"{kind:6s} {name:15s} {n:4d} {err:10.4f} {statistics.median(times):9.2f} {note}")
    print()
    print(f"{'WLF constants of time_raw.csv':42s} {'T_ref [C]':>9s} {'C1':>8s} {'C2 [C]':>8s}")
    for who, ref, c1, c2, note in wlf_rows():
        print(f"{who:42s} {ref:9.3g} {c1:8.2f} {c2:8.1f}  {note}")


if __name__ == "__main__":
    main()
