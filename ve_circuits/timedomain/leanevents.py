"""The event loop of :mod:`ve_circuits.timedomain.friction` for small systems, in plain floats.

The same laws, guards and phase logic as the general loop, on the same exact
solution, but each mode's numbers are kept as Python lists: for a system of a
few states numpy's per-call cost (~1-3 us a product on a shared machine) is
most of the work, and the general loop spends ~40 products an event.

Inside a mode the solution from ``(z, nu0, dnu)`` over ``tau`` is a sum of
exponentials plus a polynomial.  With the mode's eigen form ``Am = V diag(lam)
W`` (balanced, trusted when ``cond(V) <= 1e3``) each modal coordinate is, for
``|lam| h >= 1e-3``, ``xi(tau) = (xi0 - alpha) e^(lam tau) + alpha + beta tau``
with ``beta = -b1 / lam``, ``alpha = (beta - b0) / lam`` (``b0 = W Bm nu0``,
``b1 = W Bm dnu``), and for the slow modes its Taylor series ``c0 = xi0, c1 =
lam c0 + b0, c2 = (lam c1 + b1) / 2, cn = lam c(n-1) / n`` to ``tau^6``, exact
while ``|lam tau| <= 1e-3`` (``|lam tau|^7 / 7! < 1e-24``: the piece's
*horizon*).  A mode without a trusted eigen form (a stuck friction makes ``Am``
defective: the held velocity feeds integrators) is taken as its own series
``z(tau) = sum c_n tau^n`` with ``c_n = (Am c(n-1) + ...)/n`` when that series
ends (``Am`` nilpotent: exact at any length when it ends in floats, else over a
step) or converges fast (``|Am|_1 tau <= 1/2``).  Any other mode is handed to
the general loop for that step.  Every guard and state along the piece is then
``Re(sum_k C_k e^(lam_k tau)) + P(tau)`` with ``C_k`` and ``P`` linear in
``x = [z, nu0, dnu]``: one product per piece gives them all (conjugate pairs of
exponentials kept once, twice their coefficient).

A *piece* lives from one event to the next, across grid steps while its inputs
continue (same slope, no jump) and within its horizon; at each grid time only
its guards are evaluated (the state is not).  A guard negative there is a
crossing when it is below the tolerance of the general loop (``1e-10`` of its
terms' sizes), decided by a certain bound of the state's size from the
coefficients, or by the state itself when the bound cannot tell.  Its root is
found by Halley's method kept inside the sign-change bracket from the grid
time before (bisection when a step leaves it), from the regula-falsi point, to
``time_tol``: the exact root of the exact piece, not of an interpolant.  A guard
of one exponential and a constant, ``Re(c e^(lam tau)) + p`` (the slip of one
block on a spring: ``lam`` imaginary), starts from its closed-form root instead
(``|c| cos(w tau + arg c) = -p`` on the falling branch; ``log(-p / Re c) / lam``
for a real ``lam``) and one Halley step confirms it to ulps.  A
piece's time is counted from grid times (never from the clock's running sum),
so the event times do not drift with the float clock.  The grid's states and
the elements' work are evaluated at the end, for each kind of piece (mode and
form) at once in numpy, from the pieces' packed starts.  The events go to the
run's record as plain tuples, the budget and the Zeno watch checked inline
before each is kept (a refusal is the record's own).  An event that settled the
last time by one more switch without a projection (a stick left at once the
other way) is settled from one product of both modes' guards and the next
piece's coefficients, judged as the guards are judged one by one; any other
outcome settles one by one, and that event is not predicted again.
"""

from __future__ import annotations

import cmath
import gc
import math
from array import array
from bisect import bisect_right
from operator import mul

import numpy as np

from ve_circuits.numerics.kernels import eigen_form
from ve_circuits.timedomain.guardsearch import entered

__all__ = ["LEAN_STATES", "lean_loop"]

#: Systems of at most this many states (the linear states and the stretches) take this loop.
LEAN_STATES = 8
_SLOW = 1e-3
_TAYLOR = 7
_CACHE = 256
_NEW = object.__new__
# a mode's eigen form is used when cond(V) of its balanced form is at most this
_TRUST = 1e3


def _dot(a, b) -> float:
    return sum(map(mul, a, b))


class _Form:
    """A mode's exact solution as linear functionals of ``x = [z, nu0]`` (``[z, nu0, dnu]``
    for a ramp): every row (the guards, then the states) is ``Re(sum_k c_k e^(lam_k tau))
    + sum_n p_n tau^n`` with ``c = Mc x`` and ``p = Mp x`` (``Mc`` (R, K, nx) complex,
    ``Mp`` (R, D, nx) real; ``M`` stacks their real and imaginary parts and ``Mp``
    flattened: one real product gives every coefficient of a piece).

    ``horizon``: how far from its start a piece stays exact (a slow mode's Taylor series,
    a convergent series); ``plen``: each row's polynomial length without its zero tail.
    """

    __slots__ = ("D", "K", "M", "Sexp", "Spoly", "horizon", "lam", "lams", "ng", "nz",
                 "plen", "ramp", "rho", "single")

    def __init__(self, lam, Hexp, Hpoly, ng: int, horizon: float, ramp: bool) -> None:
        self.ramp, self.horizon, self.ng = ramp, horizon, ng
        R, K, nx = Hexp.shape
        nonzero = np.flatnonzero(np.any(Hpoly != 0.0, axis=(0, 2)))
        D = int(nonzero[-1]) + 1 if nonzero.size else 1
        Hpoly = Hpoly[:, :D]
        self.K, self.D, self.nz = K, D, R - ng
        self.lam, self.lams, self.rho = lam, lam.tolist(), lam.real.tolist()
        Mc = Hexp.reshape(R * K, nx)
        # one real product for a piece: the real parts, the imaginary parts, the polynomials
        self.M = np.ascontiguousarray(np.vstack([Mc.real, Mc.imag, Hpoly.reshape(R * D, nx)]))
        self.Sexp, self.Spoly = Hexp[ng:], Hpoly[ng:]
        plen = []
        for row in Hpoly:
            used = np.flatnonzero(np.any(row != 0.0, axis=1))
            plen.append(int(used[-1]) + 1 if used.size else 1)
        self.plen = plen
        # one guard of one exponential and a constant: the grid loop's own case
        self.single = ng == 1 and K == 1 and plen[0] == 1 and any(Hexp[0, 0])


def _pairs(lam, Hexp):
    """Keep one of each conjugate pair of exponentials (twice its coefficient): the
    rows are real, so the pair's sum is twice the real part of one."""
    keep, used = [], set()
    scale = float(np.abs(Hexp).max(initial=0.0)) + 1e-300
    for k, lk in enumerate(lam):
        if k in used:
            continue
        if lk.imag == 0.0:
            keep.append((k, 1.0))
            continue
        near = [j for j in range(len(lam)) if j != k and j not in used
                and abs(lam[j] - lk.conjugate()) <= 1e-12 * abs(lk)
                and np.abs(Hexp[:, j] - Hexp[:, k].conj()).max(initial=0.0) <= 1e-12 * scale]
        if not near:
            return lam, Hexp
        used.update((k, near[0]))
        keep.append((k, 2.0))
    idx = [k for k, _ in keep]
    return lam[idx], Hexp[:, idx] * np.array([f for _, f in keep])[None, :, None]


def _modal_form(mode: _LeanMode, lam, V, W, WB, ramp: bool) -> _Form:
    """The form of a mode with a trusted eigen form (see the module docstring)."""
    nz, p = W.shape[0], WB.shape[1]
    nx = nz + (2 * p if ramp else p)
    fast = np.abs(lam) * mode.h >= _SLOW
    safe = np.where(fast, lam, 1.0)[:, None]
    a = np.zeros((nz, nx), complex)
    alpha, beta = np.zeros_like(a), np.zeros_like(a)
    a[:, :nz], a[:, nz:nz + p], alpha[:, nz:nz + p] = W, WB / safe, -WB / safe
    if ramp:
        a[:, nz + p:], alpha[:, nz + p:], beta[:, nz + p:] = (WB / safe ** 2, -WB / safe ** 2,
                                                              -WB / safe)
    c = np.zeros((_TAYLOR, nz, nx), complex)  # the slow modes' Taylor rows
    ls = np.where(fast, 0.0, lam)[:, None]
    c[0, :, :nz] = W
    c[1] = ls * c[0]
    c[1, :, nz:nz + p] += WB
    c[2] = ls * c[1]
    if ramp:
        c[2, :, nz + p:] += WB
    c[2] /= 2
    for n in range(3, _TAYLOR):
        c[n] = ls * c[n - 1] / n
    H = np.vstack([mode.mode.Gz @ V, V])
    ng = H.shape[0] - nz
    slow = ~fast
    poly = np.zeros((H.shape[0], _TAYLOR, nx))
    poly[:, 0] = (H[:, fast] @ alpha[fast]).real
    poly[:, 1] = (H[:, fast] @ beta[fast]).real
    for n in range(_TAYLOR):
        poly[:, n] += (H[:, slow] @ c[n][slow]).real
    poly[:ng, 0, nz:nz + p] += mode.mode.Gnu
    if ramp:
        poly[:ng, 1, nz + p:] += mode.mode.Gnu
    kept, Hexp = _pairs(lam[fast], H[:, fast, None] * a[None, fast, :])
    slow_lam = np.abs(lam[slow])
    horizon = float(_SLOW / slow_lam.max()) if slow_lam.size and slow_lam.max() > 0 else np.inf
    return _Form(kept, Hexp, poly, ng, horizon, ramp)


def _series_form(mode: _LeanMode, ramp: bool) -> _Form:
    """The form of a mode taken as its own series (nilpotent or fast-converging)."""
    A, Bm = mode.mode.Am, mode.mode.Bm
    nz, p = Bm.shape
    nx = nz + (2 * p if ramp else p)
    S = np.zeros((mode.deg + 1, nz, nx))
    S[0, :, :nz] = np.eye(nz)
    S[1] = A @ S[0]
    S[1, :, nz:nz + p] += Bm
    S[2] = A @ S[1]
    if ramp:
        S[2, :, nz + p:] += Bm
    S[2] /= 2
    for n in range(3, mode.deg + 1):
        S[n] = A @ S[n - 1] / n
    Gz, Gnu = mode.mode.Gz, mode.mode.Gnu
    guards = np.einsum("rz,nzx->rnx", Gz, S)
    guards[:, 0, nz:nz + p] += Gnu
    if ramp:
        guards[:, 1, nz + p:] += Gnu
    poly = np.concatenate([guards, S.transpose(1, 0, 2)])
    horizon = mode.horizon
    if horizon == np.inf and np.any(S[nz + 1:]):  # not ended in floats: trusted over a step
        horizon = mode.h
    return _Form(np.zeros(0, complex), np.zeros((poly.shape[0], 0, nx), complex), poly,
                 Gz.shape[0], horizon, ramp)


def _gval(C, P, tau: float) -> float:
    """``Re(sum c e^(lam tau)) + P(tau)`` (``P`` highest power first)."""
    g = 0.0
    for lam, c in C:
        g += (c * cmath.exp(lam * tau)).real
    b = 0.0
    for a in P:
        b = b * tau + a
    return g + b


class _Piece:
    """One mode's exact solution from ``(z, nu0, dnu)``, starting ``off`` seconds after
    the grid time ``base`` (its ``step``; the piece's own time is counted from grid times,
    so the clock's rounding never enters the solution): the guards' and the states'
    coefficients, two products.  ``form`` None: a state the general loop gave (constant:
    a grid sample)."""

    __slots__ = ("base", "dnu", "end", "form", "g", "index", "mode", "nu0", "off", "phases",
                 "ramp", "s", "single", "step", "x", "z0")

    def state(self, tau: float) -> list[float]:
        form = self.form
        if tau <= 0 or form is None:
            return list(self.z0)
        cc, pp = self.s
        K, D = form.K, form.D
        out = []
        if K == 1:  # one exponential (one mode, or one conjugate pair)
            ng = form.ng
            e = cmath.exp(form.lams[0] * tau)
            if D == 1:  # and constants
                return [(c * e).real + b for c, b in zip(cc[ng:], pp[ng:], strict=True)]
            out = [(c * e).real for c in cc[ng:]]
        elif K:
            E = [cmath.exp(lam * tau) for lam in form.lams]
            i = form.ng * K
            for _ in range(form.nz):
                g = 0.0
                for e in E:
                    g += (cc[i] * e).real
                    i += 1
                out.append(g)
        else:
            out = [0.0] * form.nz
        if D == 1:  # constants
            return [a + b for a, b in zip(out, pp[form.ng:form.ng + form.nz], strict=True)]
        i = form.ng * D + D - 1  # each state's polynomial, highest power first
        for s in range(form.nz):
            b = pp[i]
            for j in range(i - 1, i - D, -1):
                b = b * tau + pp[j]
            out[s] += b
            i += D
        return out

    def size(self, tau: float) -> float:
        """An upper bound of ``max |z(tau), nu(tau)|`` from the coefficients' sizes."""
        form = self.form
        cc, pp = self.s
        K, D, ng = form.K, form.D, form.ng
        if K == 1 and D == 1 and not self.ramp:  # (a piece of one exponential, constants)
            rho = form.rho[0]
            return max(max(map(abs, cc[ng:])) * (math.exp(rho * tau) if rho > 0.0 else 1.0)
                       + max(map(abs, pp[ng:])), max(map(abs, self.nu0)))
        if K == 1:  # one exponential (one mode, or one conjugate pair)
            out = max(map(abs, cc[ng:]))
            if form.rho[0] > 0.0:
                out *= math.exp(form.rho[0] * tau)
        else:
            out = 0.0
            for k in range(K):
                a = max(map(abs, cc[ng * K + k::K]))
                rho = form.rho[k]
                out += a if rho <= 0.0 else a * math.exp(rho * tau)
        at = abs(tau)
        if D == 1:
            b = max(map(abs, pp[ng:]))
        else:
            b = 0.0
            for n in range(D - 1, -1, -1):
                b = b * at + max(map(abs, pp[ng * D + n::D]))
        nu = max(map(abs, self.nu0))
        if self.ramp:
            nu += at * max(map(abs, self.dnu))
        return max(out + b, nu)

    def nu(self, tau: float) -> list[float]:
        if not self.ramp:
            return self.nu0
        return [a + tau * b for a, b in zip(self.nu0, self.dnu, strict=True)]


def _piece(rec: _Record, phases, z, nu0, dnu, at: tuple[float, float, int], total,
           general: bool = False, made=None) -> _Piece:
    """A new :class:`_Piece` (recorded; made without the class call's argument tuple)."""
    self = _NEW(_Piece)
    lean = rec.lean
    self.mode = mode = lean.cache.get(phases) or lean.mode(phases)
    self.phases, self.z0, self.nu0, self.dnu = phases, z, nu0, dnu
    self.base, self.off, self.step = at
    self.index = rec.count
    rec.count += 1
    self.ramp = ramp = any(dnu)
    form = self.form = None if general else mode.forms.get(ramp) or mode.form_for(ramp)
    if form is None:
        x = self.x = z
    else:
        x = self.x = z + nu0 + dnu if ramp else z + nu0
    # the record: the piece's kind, its x, the elements' work at its start, its start
    k = mode.kinds.get(ramp + 2 * general)
    if k is None:
        k = rec.kind_of(self, general)
    rec.kind.append(k)
    _, xs, totals, starts = rec.data[k]
    xs.fromlist(x)
    totals.fromlist(total)
    starts.append(at[0])
    starts.append(at[1])
    if form is None:
        self.end, self.g, self.s, self.single = self.base, (), None, None
        return self
    self.end = self.base + self.off + form.horizon
    K = form.K
    # (the coefficients a settling's one product made, when they are of this form)
    every = made[0] if made is not None and made[1] is form else form.M.dot(x).tolist()
    n = K * (form.ng + form.nz)
    cc = list(map(complex, every[:n], every[n:2 * n])) if K else []
    pp = every[2 * n:]
    self.s = (cc, pp)
    if form.single:  # one guard of one exponential and a constant: no lists of terms
        self.single, self.g = (form.lams[0], cc[0], pp[0]), None
        return self
    self.single = None
    # each guard: its exponentials (lam, c) and its polynomial, highest power first
    D, lams, plen = form.D, form.lams, form.plen
    self.g = [(list(zip(lams, cc[r * K:r * K + K], strict=True)),
               pp[r * D + plen[r] - 1:r * D - 1:-1] if r else pp[plen[0] - 1::-1])
              for r in range(form.ng)]
    return self


def _start1(lam: complex, c: complex, p: float, lo: float, hi: float) -> float | None:
    """The root in ``(lo, hi)`` of ``Re(c e^(lam tau)) + p`` where it falls through zero,
    in closed form when ``lam`` is real (``tau = log(-p / Re c) / lam``) or imaginary
    (``|c| cos(w tau + arg c) = -p``, the falling branch ``w sin(w tau + arg c) > 0``,
    shifted by periods into the bracket); None when there is none in it."""
    s, w = lam.real, lam.imag
    if w == 0.0:  # (falling: Re c and lam of opposite signs)
        if s == 0.0 or c.real * s >= 0.0 or -p / c.real <= 0.0:
            return None
        x = math.log(-p / c.real) / s
    elif s == 0.0:
        size = abs(c)
        if not size > 0.0 or not -size <= p <= size:
            return None
        theta = math.acos(-p / size)
        x = ((theta if w > 0 else -theta) - cmath.phase(c)) / w
        period = 2.0 * math.pi / abs(w)
        x += period * math.ceil((lo - x) / period)
    else:
        return None
    return x if lo < x < hi else None


def _trusted1(lam: complex, c: complex, p: float, x: float, tol: float) -> bool:
    """Is :func:`_start1`'s root ``x`` the root to well inside ``tol``, without a Halley
    step?  Yes for a real ``lam`` (``log`` is good to an ulp: ``x`` to ``eps / |lam|``) and
    for an imaginary one away from a graze (``|p| <= 0.9 |c|``: ``acos`` within 3 ulps),
    when the rounding of ``x`` (a few ulps of ``x`` and of ``1 / |w|``) is below
    ``tol / 1000``."""
    if lam.imag != 0.0 and not abs(p) <= 0.9 * abs(c):
        return False
    return 4e-15 * (1.0 / abs(lam) + abs(x)) <= 1e-3 * tol


def _root(C, P, lo: float, hi: float, glo: float, ghi: float, tol: float,
          start: float | None = None) -> float:
    """The root in ``[lo, hi]`` (``g(lo) > 0 >= g(hi)``) of the guard ``Re(sum c
    e^(lam tau)) + P(tau)``: Halley's method kept in the bracket, from ``start`` (a closed
    form's root) or the regula-falsi point."""
    x = lo + (hi - lo) * glo / (glo - ghi) if start is None else start
    small = 1e-4 * tol
    cexp = cmath.exp
    one = len(C) == 1 and len(P) == 1  # one exponential and a constant: no loops
    if one:
        (lam, c), p = C[0], P[0]
    for _ in range(200):
        if one:  # the guard and its first two derivatives at x
            e = c * cexp(lam * x)
            de = lam * e
            g, d, dd = e.real + p, de.real, (lam * de).real
        else:
            g = d = dd = b = db = ddb = 0.0
            for lk, ck in C:
                e = ck * cexp(lk * x)
                g += e.real
                e *= lk
                d += e.real
                dd += (lk * e).real
            for a in P:
                ddb = ddb * x + 2.0 * db
                db = db * x + b
                b = b * x + a
            g, d, dd = g + b, d + db, dd + ddb
        if g == 0.0:
            return x
        if g > 0:
            lo = x
        else:
            hi = x
        if d != 0.0:  # Halley's step (Newton's when the curvature term is not smaller)
            curve, dd2 = g * dd, d * d
            step = 2.0 * g * d / (2.0 * dd2 - curve) if -dd2 < curve < dd2 else g / d
            size = step if step > 0 else -step
            if size <= small or size <= 8e-16 * (x if x > 0 else -x):  # converged (ulps)
                xn = x - step
                return lo if xn < lo else hi if xn > hi else xn
            xn = x - step
        else:
            xn = lo - 1.0
        if not lo < xn < hi:
            xn = 0.5 * (lo + hi)
        size = xn - x if xn > x else x - xn
        if size <= small or size <= 8e-16 * (xn if xn > 0 else -xn) or hi - lo <= small:
            return xn
        x = xn
    return x


def _balance(A: np.ndarray) -> np.ndarray:
    """Diagonal scaling ``d`` (powers of 2) with ``A[i, j] d[j] / d[i]`` balanced: each
    row and column of about the same 1-norm (Parlett and Reinsch; as LAPACK's gebal
    without permutations, in numpy: small systems need no scipy import)."""
    n = A.shape[0]
    B, d = np.abs(A), np.ones(n)
    np.fill_diagonal(B, 0.0)
    for _ in range(64):
        done = True
        for i in range(n):
            c, r = B[:, i].sum(), B[i, :].sum()
            if c == 0.0 or r == 0.0:
                continue
            s, f = c + r, 1.0
            while c < r / 2.0:
                f, c = f * 2.0, c * 4.0
            while c >= r * 2.0:
                f, c = f / 2.0, c / 4.0
            if (c + r) / f < 0.95 * s:
                done = False
                d[i] *= f
                B[i, :] /= f
                B[:, i] *= f
        if done:
            break
    return d


def _eigen(Am: np.ndarray):
    """The balanced eigen form ``(lam, V, W)`` of ``Am`` (``Am = V diag(lam) W``), or None
    when it is not well conditioned (``cond(V)`` of the balanced form above ``_TRUST``:
    the error would exceed a few hundred ulps) or defective."""
    if Am.shape[0] == 0:
        return None
    d = _balance(Am)
    form = eigen_form(Am * d[None, :] / d[:, None])
    if form is None or form[3] > _TRUST or not np.all(np.isfinite(form[0])):
        return None
    lam, Vb, Wb, _ = form
    return lam, d[:, None] * Vb, Wb / d[None, :]


class _LeanMode:
    """One mode (tuple of phases) as lists; ``form``: "modal", "series" or None."""

    def __init__(self, run, phases, h: float) -> None:
        mode = run.modes(phases)
        Am = mode.Am
        nz = Am.shape[0]
        self.h, self.run, self.mode = h, run, mode
        self.forms: dict[bool, _Form] = {}
        self.Gz, self.Gnu = mode.Gz.tolist(), mode.Gnu.tolist()
        self.G = np.hstack([mode.Gz, mode.Gnu]).tolist()  # over z + nu at once
        self.aG = np.abs(np.hstack([mode.Gz, mode.Gnu])).tolist()
        self.mGz = np.abs(mode.Gz).max(axis=1, initial=0.0).tolist()
        self.mGnu = np.abs(mode.Gnu).max(axis=1, initial=0.0).tolist()
        # the tolerance of a row is at most ``bound[r] * max|z, nu| + 1e-300``
        self.bound = [1e-10 * sum(a) + 1e-13 * (b + c) for a, b, c in
                      zip(self.aG, self.mGz, self.mGnu, strict=True)]
        self.targets = mode.targets
        self.moves: list = [None] * len(mode.targets)  # each row's switch, when first taken
        self.kinds: dict = {}  # the record's kind of piece, by ramp + 2 * (form is None)
        n = run.modes.n
        self.work = []
        for j, (el, ph) in enumerate(zip(run.elements, phases, strict=True)):
            if el.kind == "friction" and ph != 0:
                self.work.append((j, n + j, True, el.fk, 0.0))
            elif el.kind == "stop" and ph in (-1, 1):
                self.work.append((j, n + j, False, el.k, ph * el.gap))
        modal = _eigen(Am)
        self.form = None
        if modal is not None:
            lam, V, W = modal
            self.form, self.modal = "modal", (lam, V, W, W @ mode.Bm)
            return
        norm = float(np.abs(Am).sum(axis=0).max(initial=0.0))
        power = np.linalg.matrix_power(Am, nz) if nz else Am
        size = float(np.abs(power).sum(axis=0).max(initial=0.0))
        if size == 0.0:  # nilpotent exactly: the series ends, exact at any length
            self.deg, self.horizon = nz + 3, np.inf
        elif norm * h <= 0.5:
            self.deg, self.horizon = 24, 0.5 / norm
        elif size <= 1e-13 * norm ** nz:  # nilpotent to rounding: trusted over a step
            self.deg, self.horizon = nz + 3, h
        else:
            return
        self.form = "series"

    def form_for(self, ramp: bool) -> _Form | None:
        """The mode's :class:`_Form` (with the ramp terms or not), None without a lean form."""
        if self.form is None:
            return None
        form = self.forms.get(ramp)
        if form is None:
            if self.form == "modal":
                form = _modal_form(self, *self.modal, ramp)
            else:
                form = _series_form(self, ramp)
            self.forms[ramp] = form
        return form

    def tolerance(self, r: int, z, nu) -> float:
        """How near zero guard ``r`` counts as zero (as the general loop's tolerance)."""
        size = _dot(self.aG[r], list(map(abs, z + nu)))
        whole = self.mGz[r] * max(map(abs, z), default=0.0) + \
            self.mGnu[r] * max(map(abs, nu), default=0.0)
        return 1e-10 * size + 1e-13 * whole + 1e-300

    def violated(self, z, nu) -> list[tuple[float, int]]:
        """The guards below their tolerance at ``(z, nu)``: ``(value, row)``."""
        x = z + nu
        return self.judge([sum(map(mul, row, x)) for row in self.G], z, nu, x)

    def judge(self, every, z, nu, x) -> list[tuple[float, int]]:
        """:meth:`violated` from the rows' values ``every`` (``G . x``, ``x = z + nu``)."""
        out = []
        big = None
        for r, g in enumerate(every):
            if g < 0:
                if big is None:
                    big = max(map(abs, x))
                if g < -self.bound[r] * big - 1e-300 or g < -self.tolerance(r, z, nu):
                    out.append((g, r))
        return out

    def add_work(self, z0, z1, total) -> None:
        for j, i, friction, a, shift in self.work:
            if friction:
                total[j] += a * abs(z1[i] - z0[i])
            else:
                p0, p1 = z0[i] - shift, z1[i] - shift
                total[j] += 0.5 * a * (p1 * p1 - p0 * p0)

    def grid_work(self, Z0: np.ndarray, Z1: np.ndarray) -> np.ndarray:
        """:meth:`add_work` for many pieces at once: rows of start and end states."""
        out = np.zeros((Z0.shape[0], len(self.run.elements)))
        for j, i, friction, a, shift in self.work:
            if friction:
                out[:, j] = a * np.abs(Z1[:, i] - Z0[:, i])
            else:
                p0, p1 = Z0[:, i] - shift, Z1[:, i] - shift
                out[:, j] = 0.5 * a * (p1 * p1 - p0 * p0)
        return out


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
        # the run's event record and its limits (the list itself: appended in place)
        self.events, self.budget = run.events, run.max_events
        self.zeno = (run.zeno_count, run.zeno_span)
        self.tiny = run.time_tol * 1e-3  # what is left of a step after an event at its end
        # settling as the last time from a mode (see :meth:`settle`), by the mode's phases
        self.chains: dict[tuple[int, ...], tuple] = {}

    def mode(self, phases) -> _LeanMode:
        m = self.cache.get(phases)
        if m is None:
            if len(self.cache) >= _CACHE:
                self.cache.clear()
                self.chains.clear()
            m = self.cache[phases] = _LeanMode(self.run, phases, self.h)
        return m

    def switch(self, mode: _LeanMode, phases, r: int, z, nu, when: float):
        move = mode.moves[r]
        if move is None:
            j, target = mode.targets[r]
            project = target == 0 and self.friction[j] and self.wb[j] != 0.0
            move = mode.moves[r] = (j, phases[j], target, (*phases[:j], target, *phases[j + 1:]),
                                    (self.wz[j], self.wnu[j], self.wb[j], self.b[j])
                                    if project else None)
        j, before, target, new, project = move
        events = self.events
        count = len(events)
        n, span = self.zeno
        # the budget (counted before the event is spent) and the Zeno watch of the run's
        # record, inline; any refusal is the record's own (``_record`` raises it)
        if count < self.budget and n > 1 and (
                count < n - 1 or when - events[count + 1 - n][0] >= span):
            events.append((when, j, before, target))
        else:
            self.run._record(when, j, before, target)
        if project is not None:  # entering stick: w set exactly to zero
            wz, wnu, wb, b = project
            s = (sum(map(mul, wz, z)) + sum(map(mul, wnu, nu))) / wb
            z = [x - c * s for x, c in zip(z, b, strict=True)]
        return new, z

    def settle(self, phases, z, nu, when: float, key=None):
        """Switch violated guards at one instant until none is (bounded).  Returns the
        phases, the state and the new piece's coefficients with their form, or None.

        ``key``: the event that led here (its mode's phases and guard row; None for a
        ramp).  When the phases settled after that event the last time by one switch
        without a projection (a stick left at once the other way), one product gives both
        modes' guards and the next mode's coefficients; the guards are judged as
        :meth:`_LeanMode.violated` judges them.  Any other outcome settles as usual, and
        that event is not predicted again."""
        chain = None if key is None else self.chains.get(key)
        if chain:
            first, r, last, Q, n, form = chain
            x = z + nu
            every = Q.dot(x).tolist()
            bad = first.judge(every[:n], z, nu, x)
            if bad and min(bad)[1] == r:
                after, z = self.switch(first, phases, r, z, nu, when)
                if not last.judge(every[n:n + len(last.G)], z, nu, x):
                    return after, z, (every[n + len(last.G):], form)
                self.chains[key] = False
                return self._settle(after, z, nu, when, {phases, after}, 1, None)
            self.chains[key] = False
            key = None
        return self._settle(phases, z, nu, when, {phases}, 0, key)

    def _settle(self, phases, z, nu, when: float, seen, done: int, key):
        """:meth:`settle` as usual (``done`` switches made, ``seen`` the phases met),
        keeping a one-switch settling after the event ``key`` for the next time."""
        cache, path = self.cache, []
        for _ in range(done, 4 * len(phases) + 4):
            mode = cache.get(phases) or self.mode(phases)
            bad = mode.violated(z, nu)
            if not bad:  # consistent
                if len(path) == 1 and key is not None and key not in self.chains:
                    self._keep(key, path[0], mode)
                return phases, z, None
            r = min(bad)[1]
            path.append((mode, r))
            phases, z = self.switch(mode, phases, r, z, nu, when)
            if phases in seen and len(seen) > 2 * len(phases) + 2:
                break
            seen.add(phases)
        self.run.no_consistent_phase(when)

    def _keep(self, key, step, last: _LeanMode) -> None:
        """Keep the settling after the event ``key`` by ``step`` (mode, row) to ``last``:
        its one product, when the switch projects nothing and ``last`` has a lean form
        (else the event is not predicted)."""
        first, r = step
        form = last.form_for(False)
        if first.moves[r][4] is not None or form is None or not first.G or not last.G:
            self.chains[key] = False
            return
        Q = np.vstack([np.array(first.G), np.array(last.G), form.M])
        self.chains[key] = (first, r, last, Q, len(first.G), form)

    def crossing(self, piece: _Piece, lo: float, hi: float):
        """The earliest root in ``[lo, hi]`` of the piece's guards violated at ``hi`` (as
        :meth:`_LeanMode.violated`, most without the state: by a bound of its size), as
        (tau, row), or None."""
        if piece.single is not None:
            return self.crossing1(piece, lo, hi)
        best = big = z = None
        mode, tol = piece.mode, self.run.time_tol
        for r, (C, P) in enumerate(piece.g):
            ghi = _gval(C, P, hi)
            if ghi >= 0:
                continue
            if big is None:
                big = piece.size(hi)
            if not ghi < -mode.bound[r] * big - 1e-300:  # the bound cannot tell: the state
                if z is None:
                    z = piece.state(hi)
                if not ghi < -mode.tolerance(r, z, piece.nu(hi)):
                    continue
            g0 = _dot(mode.G[r], piece.x) if lo == 0.0 else _gval(C, P, lo)
            a, glo = lo, g0
            if g0 <= 0.0:  # at zero (just entered): where does it turn positive?
                a, glo = self._entered(piece, r, C, P, lo, hi, g0)
                if a is None:
                    return lo, r
            root = _root(C, P, a, hi, glo, ghi, tol)
            if best is None or root < best[0]:
                best = (root, r)
        return best

    def crossing1(self, piece: _Piece, lo: float, hi: float):
        """:meth:`crossing` of a piece of one guard ``Re(c e^(lam tau)) + p``: its root
        started from the closed form where there is one (``lam`` real or imaginary)."""
        lam, c, p = piece.single
        ghi = (c * cmath.exp(lam * hi)).real + p
        if ghi >= 0:
            return None
        mode = piece.mode
        if not ghi < -mode.bound[0] * piece.size(hi) - 1e-300 and not ghi < -mode.tolerance(
                0, piece.state(hi), piece.nu(hi)):  # the bound cannot tell: the state can
            return None
        g0 = _dot(mode.G[0], piece.x) if lo == 0.0 else (c * cmath.exp(lam * lo)).real + p
        a, glo = lo, g0
        C, P = ((lam, c),), (p,)
        if g0 <= 0.0:  # at zero (just entered): where does it turn positive?
            a, glo = self._entered(piece, 0, C, P, lo, hi, g0)
            if a is None:
                return lo, 0
        tol = self.run.time_tol
        x = _start1(lam, c, p, a, hi)
        if x is not None and _trusted1(lam, c, p, x, tol):
            return x, 0
        return _root(C, P, a, hi, glo, ghi, tol, x), 0

    def _entered(self, piece: _Piece, r: int, C, P, lo: float, hi: float, g0: float):
        """A guard at or below zero at ``lo`` (just entered): the first probe time above
        ``lo`` where it is positive and its value (a start a little above zero brackets the
        root as the probes would: :func:`~ve_circuits.timedomain.guardsearch.entered`'s
        probes), or ``(None, None)``: the crossing is at ``lo``."""
        got = entered(lambda x: _gval(C, P, x), lo, hi, 0.0)
        # (a guard of a few states leaves zero at a low order in tau: one that is not
        # positive at any probe has crossed at lo, band or not)
        if got is None or got[1] <= 0 or (
                g0 < 0 and g0 < -piece.mode.tolerance(r, piece.state(lo), piece.nu(lo))):
            return None, None
        return got


def _general(lean: _Lean, phases, z, t0: float, h: float, nu0, dnu, total):
    """One (partial) step by the general loop (a mode without a lean form)."""
    ph, zz, work = lean.run.step(phases, np.array(z), t0, h, np.array(nu0), np.array(dnu))
    for j in range(len(total)):
        total[j] += float(work[j])
    return ph, zz.tolist()


class _Record:
    """The pieces met (each with the elements' work at its start) and, for each grid
    time, the piece it falls in."""

    def __init__(self, lean: _Lean) -> None:
        self.lean = lean
        self.count = 0  # pieces met (only their numbers are kept, packed by kind)
        self.samples = array("q")
        self.kinds: dict[tuple, int] = {}  # (phases, form) -> its number
        self.kind = array("q")  # of each piece
        # of each kind: its first piece, and its pieces' x, totals and (base, off), flat
        self.data: list[list] = []  # [first piece, x, totals, (base, off)]

    def kind_of(self, piece: _Piece, general: bool) -> int:
        """The number of the piece's kind (mode and form), a new kind packed when first met."""
        kinds = self.kinds
        k = piece.mode.kinds[piece.ramp + 2 * general] = kinds.setdefault(
            (piece.phases, id(piece.form)), len(kinds))
        if k == len(self.data):  # (packed while the numbers are fresh in the cache)
            self.data.append([piece, array("d"), array("d"), array("d")])
        return k


def _advance(rec: _Record, piece: _Piece, i: int, grid, total) -> _Piece:
    """Grid step ``i`` from ``piece`` with every event inside it (as :meth:`_Run.step`);
    ``grid``: the times, inputs, slopes, zero slopes and which steps start afresh.
    Returns the piece the step's end falls in (its sample recorded)."""
    lean = rec.lean
    tl, ul, sl, zeros, fresh = grid
    t0, t1 = tl[i], tl[i + 1]
    if piece.form is None or (piece.step < i and (fresh[i] or t1 > piece.end)):
        z = piece.state((t0 - piece.base) - piece.off)  # re-anchored at the grid time
        piece.mode.add_work(piece.z0, z, total)
        piece = _piece(rec, piece.phases, z, ul[i] + sl[i] + [1.0], sl[i] + zeros + [0.0],
                       (t0, 0.0, i), total)
    tiny = lean.tiny
    while True:
        if piece.form is None:  # no lean form: the general loop for the rest of the step
            at = (piece.base - t0) + piece.off
            before = list(total)
            phases, z = _general(lean, piece.phases, piece.z0, t0 + at, (t1 - t0) - at,
                                 piece.nu0, piece.dnu, total)
            settled = lean.run.at_start
            if settled is not None and at == 0.0:  # an event at t0 itself: its sample
                first = _piece(rec, settled[0], settled[1].tolist(), [], [], (t0, 0.0, i),
                               before, general=True)  # is the state just after it
                rec.samples[-1] = first.index
            piece = _piece(rec, phases, z, [], [], (t1, 0.0, i + 1), total, general=True)
            break
        back = (t0 - piece.base) - piece.off  # the step's start in the piece's time
        hi = (t1 - t0) + back
        hit = lean.crossing(piece, back if back > 0.0 else 0.0, hi)
        if hit is None:
            break
        tau, r = hit
        z = piece.state(tau)
        piece.mode.add_work(piece.z0, z, total)
        nu = piece.nu(tau) if piece.ramp else piece.nu0
        off = tau - back  # the event, from the step's start
        phases, z = lean.switch(piece.mode, piece.phases, r, z, nu, t0 + off)
        phases, z, made = lean.settle(phases, z, nu, t0 + off,
                                      None if piece.ramp else (piece.phases, r))
        left = (t1 - t0) - off
        piece = _piece(rec, phases, z, nu, piece.dnu, (t0, off, i), total, left <= tiny, made)
        if off == 0.0:  # an event at t0 itself: its sample is the state just after it
            rec.samples[-1] = piece.index
        if left <= tiny:
            break
    rec.samples.append(piece.index)
    return piece


def _continuing(u: np.ndarray, slopes: np.ndarray, steps: np.ndarray) -> list[bool]:
    """For each step: do its inputs continue the step before's ramp (same slope, no jump)?"""
    if u.shape[1] == 0:
        return [True] * slopes.shape[0]
    same = np.all(slopes[1:] == slopes[:-1], axis=1)
    ends = u[:-2] + slopes[:-1] * steps[:-1, None]
    scale = np.abs(u[1:-1]) + np.abs(u[:-2]) + np.abs(ends)
    joined = np.all(np.abs(ends - u[1:-1]) <= 1e-13 * scale, axis=1)
    return [True, *(same & joined).tolist()]


def lean_loop(run, t: np.ndarray, steps: np.ndarray, u: np.ndarray, slopes: np.ndarray,
              z: np.ndarray, phases: tuple[int, ...]):
    """States, phases and the elements' work on the grid ``t`` (its ``steps``), or None
    when a piece's terms cancelled (:func:`cancelled`: the caller runs the general loop).

    ``run`` is the general loop's run (:mod:`ve_circuits.timedomain.friction`): its
    modes, budget, event record and phase logic; only systems without viscous parts
    or power terms (the work is exact from the stretches).  Returns ``(Z, PH, W)``.
    """
    collect = gc.isenabled()
    gc.disable()  # the loop makes many small lists and no cycles: no collector passes
    try:
        rec = _loop(run, t, steps, u, slopes, z, phases)
        Z, PH, W = _grid(rec, t, z.size, len(run.elements))
        return None if cancelled(rec, Z) else (Z, PH, W)
    finally:
        if collect:
            gc.enable()


#: A piece whose terms for a state exceed this many times the state's size over the run
#: cancels: their sum keeps fewer than ~9 of its digits (the terms' rounding, ~1e-16
#: of them, passes 1e-9 of the state's size)
CANCELLING = 1e5


def cancelled(rec: _Record, Z: np.ndarray) -> bool:
    """Whether any piece's state is a sum of terms much larger than the state itself.

    A fast mode's coordinate along a piece is ``(xi0 - alpha) e^(lam tau) + alpha +
    beta tau``: under a force that would carry the state far away (``alpha``: the
    particular solution) a piece that ends soon after it starts (a huge friction force
    stopping a light mass within picoseconds) is a difference of two large numbers.  For
    each state, its exponential terms and constant, summed in modulus (``|M| |x|`` over
    the piece's coefficient rows, every piece of a kind at once), against the largest
    size the state has on the grid and at the pieces' starts, beyond
    :data:`CANCELLING`: then the general loop's ``phi`` functions, which carry the
    increment itself, give the run exactly.
    """
    nz = Z.shape[1]
    scale = np.abs(Z).max(axis=0, initial=0.0)
    packed = []
    for first, xs, _, _ in rec.data:
        if first.form is None:
            continue
        X = np.abs(np.frombuffer(xs, dtype=float).reshape(-1, len(first.x)))
        scale = np.maximum(scale, X[:, :nz].max(axis=0, initial=0.0))
        packed.append((first.form, X))
    for form, X in packed:
        R, K, D = form.ng + form.nz, form.K, form.D
        aM = np.abs(form.M)
        terms = np.zeros((form.nz, aM.shape[1]))
        for s in range(form.nz):
            r = form.ng + s
            rows = [r * K + k for k in range(K)] + [R * K + r * K + k for k in range(K)]
            terms[s] = aM[rows].sum(axis=0) + aM[2 * R * K + r * D]
        sizes = X @ terms.T  # each piece's terms of each state, in modulus
        if np.any(sizes > CANCELLING * scale + 1e-300):
            return True
    return False


def _loop(run, t, steps, u, slopes, z, phases) -> _Record:
    """The grid steps: inside a piece only its guards at each grid time."""
    rec = _Record(_Lean(run, float(np.max(steps))))
    tl, ul, sl = t.tolist(), u.tolist(), slopes.tolist()
    zeros = [0.0] * u.shape[1]
    n = t.size - 1
    starts = ~np.array(_continuing(u, slopes, steps), dtype=bool)
    fresh = starts.tolist()
    # after[i]: the first step j >= i (i >= 1) whose inputs start afresh (n: none)
    after = np.minimum.accumulate(np.where(starts, np.arange(n), n)[::-1])[::-1].tolist()
    after[0] = n
    after.append(n)
    total = [0.0] * len(run.elements)
    piece = _piece(rec, phases, z.tolist(), ul[0] + sl[0] + [1.0], sl[0] + zeros + [0.0],
                   (tl[0], 0.0, 0), total)
    samples = rec.samples
    samples.append(piece.index)
    cexp = cmath.exp
    grid = (tl, ul, sl, zeros, fresh)
    i = 0
    while i < n:
        # the steps the piece reaches as it is: within its horizon, its inputs continued
        end, j = piece.end, piece.step + 1
        stop = after[i if j < i else n if j > n else j]
        if end < tl[stop]:  # the piece's horizon ends first
            stop = bisect_right(tl, end, 0, stop) - 1
        base, off, index = piece.base, piece.off, piece.index
        first = i
        if piece.single is not None:  # one guard, one exponential, a constant
            lam, c, p = piece.single
            while i < stop and (c * cexp(lam * ((tl[i + 1] - base) - off))).real + p >= 0:
                i += 1
        else:
            while i < stop and _clear(piece.g, (tl[i + 1] - base) - off):
                i += 1
        if i > first:  # the grid times inside the piece
            samples.fromlist([index] * (i - first))
        if i == n:
            break
        piece = _advance(rec, piece, i, grid, total)
        i += 1
    return rec


def _clear(guards, tau: float) -> bool:
    """Every guard of a piece non-negative at ``tau``."""
    cexp = cmath.exp
    for C, P in guards:
        g = 0.0
        for lam, c in C:
            g += (c * cexp(lam * tau)).real
        b = 0.0
        for a in P:
            b = b * tau + a
        if g + b < 0:
            return False
    return True


def _grid(rec: _Record, t: np.ndarray, nz: int, q: int):
    """``(Z, PH, W)`` at the grid times, each kind of piece (one form) evaluated at once."""
    idx = np.frombuffer(rec.samples, dtype=np.int64)
    kinds = np.frombuffer(rec.kind, dtype=np.int64)
    row = np.empty_like(kinds)  # each piece's number among its kind's (kinds in order)
    order = np.argsort(kinds, kind="stable")
    counts = np.bincount(kinds, minlength=len(rec.data))
    row[order] = np.arange(kinds.size) - np.repeat(np.cumsum(counts) - counts, counts)
    kind, row = kinds[idx], row[idx]
    Z, W = np.empty((t.size, nz)), np.empty((t.size, q))
    PH = np.empty((t.size, q), dtype=int)
    for k, (first, xs, totals, starts) in enumerate(rec.data):
        rows = np.flatnonzero(kind == k)
        if rows.size == 0:
            continue
        which = row[rows]
        X = np.frombuffer(xs, dtype=float).reshape(-1, len(first.x))
        W0 = np.frombuffer(totals, dtype=float).reshape(-1, q)[which]
        PH[rows] = first.phases
        if first.form is None:
            Z[rows], W[rows] = X[which, :nz], W0
            continue
        start = np.frombuffer(starts, dtype=float).reshape(-1, 2)[which]
        s = np.maximum((t[rows] - start[:, 0]) - start[:, 1], 0.0)
        Z[rows] = zs = _states(first.form, X, which, s)
        W[rows] = W0 + first.mode.grid_work(X[which, :nz], zs)
    return Z, PH, W


def _states(form: _Form, X: np.ndarray, which: np.ndarray, s: np.ndarray) -> np.ndarray:
    """The states of the pieces ``X[which]`` at their times ``s``, all at once (each
    piece's coefficients once, then every sample of it)."""
    nz = form.Spoly.shape[0]
    D, K = form.Spoly.shape[1], form.lam.size
    P = (X @ form.Spoly.reshape(nz * D, -1).T).reshape(-1, nz, D)[which]
    zs = P[:, :, D - 1].copy()
    for n in range(D - 2, -1, -1):
        zs *= s[:, None]
        zs += P[:, :, n]
    if K:
        C = (X @ form.Sexp.reshape(nz * K, -1).T).reshape(-1, nz, K)[which]
        zs += (C * np.exp(s[:, None] * form.lam[None, :])[:, None, :]).real.sum(axis=2)
    zero = s <= 0
    zs[zero] = X[which[zero], :nz]
    return zs
