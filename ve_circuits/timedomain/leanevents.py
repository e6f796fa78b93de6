"""The event loop of :mod:`ve_circuits.timedomain.friction` for small systems, in plain floats.

The same laws, guards and phase logic as the general loop, on the same exact
solution, but each mode's numbers are kept as Python lists: for a system of a
few states numpy's per-call cost (~1-3 us a product on a shared machine) is
most of the work, and the general loop spends ~40 products an event.

Inside a mode the solution from ``(z, nu0, dnu)`` over ``tau`` is a sum of
exponentials plus a polynomial.  With the mode's eigen form ``Am = V diag(lam)
W`` each modal coordinate is, for ``|lam| h >= 1e-3``,
``xi(tau) = (xi0 - alpha) e^(lam tau) + alpha + beta tau`` with
``beta = -b1 / lam``, ``alpha = (beta - b0) / lam`` (``b0 = W Bm nu0``,
``b1 = W Bm dnu``), and for the slow modes its Taylor series
``c0 = xi0, c1 = lam c0 + b0, c2 = (lam c1 + b1) / 2, cn = lam c(n-1) / n`` to
``tau^6`` (``|lam tau|^7 / 7! < 1e-24``).  A mode without a trusted eigen form
(a stuck friction makes ``Am`` defective: the held velocity feeds integrators)
is taken as its own series ``z(tau) = sum c_n tau^n`` with the vectors
``c_n = (Am c(n-1) + ...)/n`` when that series ends (``Am`` nilpotent to
rounding) or converges fast (``|Am|_1 h <= 1/2``).  Any other mode is handed to
the general loop for that step.  A guard along the piece is then
``g(tau) = Re(sum_k C_k e^(lam_k tau)) + P(tau)``, and its root is found by
Newton's method kept inside a sign-change bracket (bisection when a step leaves
it), from the regula-falsi point, to ``time_tol``: the exact root of the exact
piece, not of an interpolant.  Full grid steps use the mode's block exponential.
"""

from __future__ import annotations

import cmath
from operator import mul

import numpy as np

__all__ = ["LEAN_STATES", "lean_loop"]

#: Systems of at most this many states (the linear states and the stretches) take this loop.
LEAN_STATES = 8
_SLOW = 1e-3
_TAYLOR = 7
_CACHE = 256
_PROBES = (48, 36, 26, 18, 12, 8, 5, 3, 2, 1)


def _dot(a, b) -> float:
    return sum(map(mul, a, b))


class _Piece:
    """One mode's exact solution from a start: ``state(tau)`` and ``guard(r)`` coefficients."""

    __slots__ = ("fast", "mode", "series", "slow", "z0")

    def __init__(self, mode: _LeanMode, z, nu0, dnu) -> None:
        self.mode = mode
        self.z0 = z
        if mode.form == "series":
            A, Bm = mode.A, mode.Bm
            c1 = [_dot(a, z) + _dot(b, nu0) for a, b in zip(A, Bm, strict=True)]
            c2 = [(_dot(a, c1) + _dot(b, dnu)) / 2 for a, b in zip(A, Bm, strict=True)]
            series = [list(z), c1, c2]
            for n in range(3, mode.deg + 1):
                prev = series[-1]
                series.append([_dot(a, prev) / n for a in A])
            self.series = series
            return
        xi0 = [_dot(w, z) for w in mode.W]
        b0 = [_dot(w, nu0) for w in mode.WB]
        b1 = [_dot(w, dnu) for w in mode.WB] if any(dnu) else [0.0] * len(mode.WB)
        fast, slow = [], []
        for k, lam in enumerate(mode.lam):
            if abs(lam) * mode.h >= _SLOW:
                beta = -b1[k] / lam
                alpha = (beta - b0[k]) / lam
                fast.append((k, lam, xi0[k] - alpha, alpha, beta))
            else:
                c = [xi0[k], lam * xi0[k] + b0[k]]
                c.append((lam * c[1] + b1[k]) / 2)
                for n in range(3, _TAYLOR):
                    c.append(lam * c[-1] / n)
                slow.append((k, c))
        self.fast, self.slow = fast, slow

    def state(self, tau: float) -> list[float]:
        mode = self.mode
        if tau <= 0:
            return list(self.z0)
        if mode.form == "series":
            out = list(self.series[-1])
            for c in reversed(self.series[:-1]):
                out = [o * tau + x for o, x in zip(out, c, strict=True)]
            return out
        xi = [0j] * len(mode.lam)
        for k, lam, a, alpha, beta in self.fast:
            xi[k] = a * cmath.exp(lam * tau) + alpha + beta * tau
        for k, c in self.slow:
            v = c[-1]
            for x in reversed(c[:-1]):
                v = v * tau + x
            xi[k] = v
        return [_dot(row, xi).real for row in mode.V]

    def guard(self, r: int, nu0, dnu) -> tuple[list, list[float]]:
        """``(C, P)``: guard ``r`` is ``Re(sum c e^(lam tau)) + sum P[n] tau^n``."""
        mode = self.mode
        gnu = mode.Gnu[r]
        if mode.form == "series":
            poly = [_dot(mode.Gz[r], c) for c in self.series]
            poly[0] += _dot(gnu, nu0)
            poly[1] += _dot(gnu, dnu)
            return [], poly
        G = mode.Gm[r]
        poly = [0.0] * _TAYLOR
        C = []
        p0, p1 = _dot(gnu, nu0), _dot(gnu, dnu)
        for k, lam, a, alpha, beta in self.fast:
            C.append((lam, G[k] * a))
            p0 += (G[k] * alpha).real
            p1 += (G[k] * beta).real
        for k, c in self.slow:
            for n, x in enumerate(c):
                poly[n] += (G[k] * x).real
        poly[0] += p0
        poly[1] += p1
        while len(poly) > 1 and poly[-1] == 0.0:
            poly.pop()
        return C, poly


def _value(C, poly, tau: float) -> tuple[float, float]:
    """The guard and its derivative at ``tau``."""
    g = d = 0.0
    for lam, c in C:
        e = c * cmath.exp(lam * tau)
        g += e.real
        d += (lam * e).real
    b, der = poly[-1], 0.0
    for a in reversed(poly[:-1]):
        der = der * tau + b
        b = b * tau + a
    return g + b, d + der


def _root(C, poly, lo: float, hi: float, glo: float, ghi: float, tol: float) -> float:
    """The root in ``[lo, hi]`` (``g(lo) > 0 >= g(hi)``): Newton kept in the bracket."""
    x = lo + (hi - lo) * glo / (glo - ghi)
    for _ in range(200):
        g, d = _value(C, poly, x)
        if g == 0.0:
            return x
        if g > 0:
            lo = x
        else:
            hi = x
        xn = x - g / d if d != 0.0 else lo - 1.0
        if not lo < xn < hi:
            xn = 0.5 * (lo + hi)
        if abs(xn - x) <= max(1e-4 * tol, 8e-16 * abs(xn)) or hi - lo <= 1e-4 * tol:
            return xn
        x = xn
    return x


class _LeanMode:
    """One mode (tuple of phases) as lists; ``form``: "modal", "series" or None."""

    def __init__(self, run, phases, h: float) -> None:
        mode = run.modes(phases)
        Am = mode.Am
        nz = Am.shape[0]
        self.h, self.run, self.mode = h, run, mode
        self.E: dict[float, list] = {}
        self.Gz, self.Gnu = mode.Gz.tolist(), mode.Gnu.tolist()
        self.G = np.hstack([mode.Gz, mode.Gnu]).tolist()  # over z + nu at once
        self.aG = np.abs(np.hstack([mode.Gz, mode.Gnu])).tolist()
        self.mGz = np.abs(mode.Gz).max(axis=1, initial=0.0).tolist()
        self.mGnu = np.abs(mode.Gnu).max(axis=1, initial=0.0).tolist()
        self.targets = mode.targets
        n = run.modes.n
        self.work = []
        for j, (el, ph) in enumerate(zip(run.elements, phases, strict=True)):
            if el.kind == "friction" and ph != 0:
                self.work.append((j, n + j, True, el.fk, 0.0))
            elif el.kind == "stop" and ph in (-1, 1):
                self.work.append((j, n + j, False, el.k, ph * el.gap))
        modal = run._modal(phases)
        self.form = None
        if modal is not None:
            lam, V, W, WB = modal
            self.form = "modal"
            self.lam, self.V, self.W, self.WB = lam.tolist(), V.tolist(), W.tolist(), WB.tolist()
            self.Gm = (mode.Gz @ V).tolist()
            return
        norm = float(np.abs(Am).sum(axis=0).max(initial=0.0))
        power = np.linalg.matrix_power(Am, nz) if nz else Am
        if norm * h <= 0.5:
            self.deg = 24
        elif float(np.abs(power).sum(axis=0).max(initial=0.0)) <= 1e-13 * norm ** nz:
            self.deg = nz + 3
        else:
            return
        self.form = "series"
        self.A, self.Bm = Am.tolist(), mode.Bm.tolist()

    def full(self, z, nu0, dnu, h: float) -> list[float]:
        """The state after a whole grid step ``h`` (the block exponential, kept per step)."""
        E = self.E.get(h)
        if E is None:
            if len(self.E) >= 8:
                self.E.clear()
            block = self.run._block(self.mode, h)
            p = self.mode.Bm.shape[1]
            E = self.E[h] = (block[:, :-p].tolist(), block[:, -p:].tolist())
        x = z + nu0
        if any(dnu):
            return [_dot(row, x) + _dot(r1, dnu) for row, r1 in zip(*E, strict=True)]
        return [_dot(row, x) for row in E[0]]

    def tolerance(self, r: int, z, nu) -> float:
        """How near zero guard ``r`` counts as zero (as the general loop's tolerance)."""
        size = _dot(self.aG[r], list(map(abs, z + nu)))
        whole = self.mGz[r] * max(map(abs, z), default=0.0) + \
            self.mGnu[r] * max(map(abs, nu), default=0.0)
        return 1e-10 * size + 1e-13 * whole + 1e-300

    def violated(self, z, nu) -> list[tuple[float, int]]:
        out = []
        x = z + nu
        for r, row in enumerate(self.G):
            g = _dot(row, x)
            if g < 0 and g < -self.tolerance(r, z, nu):
                out.append((g, r))
        return out

    def add_work(self, z0, z1, total) -> None:
        for j, i, friction, a, shift in self.work:
            if friction:
                total[j] += a * abs(z1[i] - z0[i])
            else:
                p0, p1 = z0[i] - shift, z1[i] - shift
                total[j] += 0.5 * a * (p1 * p1 - p0 * p0)


class _Lean:
    """The loop's state: the run, its lean modes, the projection data."""

    def __init__(self, run, h: float) -> None:
        self.run, self.h = run, h
        self.cache: dict[tuple[int, ...], _LeanMode] = {}
        M = run.modes
        self.b = M.Bzf.T.tolist()
        self.wz, self.wnu = M.Wz.tolist(), M.Wnu.tolist()
        self.wb = [float(M.Wz[j] @ M.Bzf[:, j]) for j in range(M.q)]
        self.friction = [el.kind == "friction" for el in run.elements]

    def mode(self, phases) -> _LeanMode:
        m = self.cache.get(phases)
        if m is None:
            if len(self.cache) >= _CACHE:
                self.cache.clear()
            m = self.cache[phases] = _LeanMode(self.run, phases, self.h)
        return m

    def switch(self, mode: _LeanMode, phases, r: int, z, nu, when: float):
        j, target = mode.targets[r]
        self.run._record(when, j, phases[j], target)
        new = (*phases[:j], target, *phases[j + 1:])
        if self.friction[j] and target == 0 and self.wb[j] != 0.0:
            s = (_dot(self.wz[j], z) + _dot(self.wnu[j], nu)) / self.wb[j]
            z = [x - b * s for x, b in zip(z, self.b[j], strict=True)]
        return new, z

    def settle(self, phases, z, nu, when: float):
        seen = {phases}
        for _ in range(4 * len(phases) + 4):
            mode = self.mode(phases)
            bad = mode.violated(z, nu)
            if not bad:
                return phases, z
            phases, z = self.switch(mode, phases, min(bad)[1], z, nu, when)
            if phases in seen and len(seen) > 2 * len(phases) + 2:
                break
            seen.add(phases)
        self.run.no_consistent_phase(when)

    def crossing(self, mode: _LeanMode, piece: _Piece, z, nu0, dnu, h: float, bad):
        """The earliest guard root in ``[0, h]`` as (time, row), or None (marginal)."""
        best = None
        tol = self.run.time_tol
        for _, r in bad:
            C, poly = piece.guard(r, nu0, dnu)
            g0 = _dot(mode.G[r], z + nu0)
            tol0 = mode.tolerance(r, z, nu0)
            lo, glo = 0.0, g0
            if g0 <= tol0:  # at zero (just entered): where does it turn positive?
                lo = None
                for k in _PROBES:
                    x = h * 0.5 ** k
                    gx = _value(C, poly, x)[0]
                    if gx > 0:
                        lo, glo = x, gx
                        break
                if lo is None or g0 < -tol0:
                    return 0.0, r
            ghi = _value(C, poly, h)[0]
            if ghi > 0:  # marginal: the full step and the piece differ in the last bits
                continue
            root = _root(C, poly, lo, h, glo, ghi, tol)
            if best is None or root < best[0]:
                best = (root, r)
        return best


def _general(lean: _Lean, phases, z, t0: float, h: float, nu0, dnu, total):
    """One (partial) step by the general loop (a mode without a lean form)."""
    ph, zz, work = lean.run.step(phases, np.array(z), t0, h, np.array(nu0), np.array(dnu))
    for j in range(len(total)):
        total[j] += float(work[j])
    return ph, zz.tolist()


def _step(lean: _Lean, phases, z, t0: float, h: float, nu0, dnu, total):
    """One grid step with every event inside it (as :meth:`_Run.step`)."""
    mode = lean.mode(phases)
    if mode.form is None:
        return _general(lean, phases, z, t0, h, nu0, dnu, total)
    left, t, piece = h, t0, None
    while True:
        z_end = mode.full(z, nu0, dnu, h) if piece is None else piece.state(left)
        nu_end = [a + left * b for a, b in zip(nu0, dnu, strict=True)]
        bad = mode.violated(z_end, nu_end)
        hit = None
        if bad:
            piece = piece or _Piece(mode, z, nu0, dnu)
            hit = lean.crossing(mode, piece, z, nu0, dnu, left, bad)
        if hit is None:
            mode.add_work(z, z_end, total)
            return phases, z_end
        tau, r = hit
        z_t = piece.state(tau)
        mode.add_work(z, z_t, total)
        nu0 = [a + tau * b for a, b in zip(nu0, dnu, strict=True)]
        t, left = t + tau, left - tau
        phases, z = lean.switch(mode, phases, r, z_t, nu0, t)
        phases, z = lean.settle(phases, z, nu0, t)
        if left <= lean.run.time_tol * 1e-3:
            return phases, z
        mode = lean.mode(phases)
        if mode.form is None:
            return _general(lean, phases, z, t, left, nu0, dnu, total)
        piece = _Piece(mode, z, nu0, dnu)


def lean_loop(run, t: np.ndarray, steps: np.ndarray, u: np.ndarray, slopes: np.ndarray,
              z: np.ndarray, phases: tuple[int, ...]):
    """States, phases and the elements' work on the grid ``t`` (its ``steps``).

    ``run`` is the general loop's run (:mod:`ve_circuits.timedomain.friction`): its
    modes, budget, event record and phase logic; only systems without viscous parts
    or power terms (the work is exact from the stretches).  Returns ``(Z, PH, W)``.
    """
    q = len(run.elements)
    lean = _Lean(run, float(np.max(steps)))
    hl = steps.tolist()
    ul, sl = u.tolist(), slopes.tolist()
    zeros = [0.0] * u.shape[1]
    zl = z.tolist()
    Zs, PHs = [zl], [phases]
    total = [0.0] * q
    Ws = [list(total)]
    for i in range(t.size - 1):
        s = sl[i]
        phases, zl = _step(lean, phases, zl, float(t[i]), hl[i], ul[i] + s + [1.0],
                           s + zeros + [0.0], total)
        Zs.append(zl)
        PHs.append(phases)
        Ws.append(list(total))
    return np.array(Zs), np.array(PHs, dtype=int).reshape(t.size, q), np.array(Ws).reshape(
        t.size, q)
