"""Quasi-static solver: minimise the energy of a rest state from the last shape.

Two minimisers share one strong-Wolfe line search and one set of stop rules:

- ``ncg``: the paper's nonlinear conjugate gradient (Polak-Ribière+, restarts when not a descent);
- ``lbfgs`` (default): L-BFGS whose initial inverse Hessian is a prefactored constant stiffness
  matrix (Liu, Bouaziz & Kavan 2017): the membrane's edge stiffnesses as a weighted graph Laplacian
  (bending left out, see :func:`stiffness_matrix`), factorised once per rest state (CHOLMOD);
- ``lbfgs_newton``: L-BFGS whose initial Hessian is the exact membrane + ``shell`` Hessian
  (:mod:`.hessian`) blended with that stiffness until it factors (:class:`NewtonPreconditioner`,
  MKL PARDISO's supernodal factor: :class:`growcli.cholesky.Supernodal`), refactored at each minimisation's start, every :data:`REFACTOR_EVERY` iterations and when its
  direction is not a descent one.

Stop rules (docs/model.md §1), checked after every iteration, first match wins:
``force`` (largest vertex force ≤ ``force_tol · Y t h̄``), ``energy`` (relative energy change ≤
``tol``), ``max_iterations``; ``stalled`` when the line search can make no progress at machine
precision (the energy has converged as far as float64 can tell).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numba as nb
import numpy as np
import scipy.sparse as sp
from threadpoolctl import threadpool_limits

from .. import cholesky
from ..streams import stream
from . import hessian, stability
from .objective import Objective
from .shell import ShellParams

METHODS = ("lbfgs", "ncg", "lbfgs_newton")
#: ``lbfgs_newton`` refactors its initial Hessian after this many iterations of a minimisation
REFACTOR_EVERY = 40


@dataclass(frozen=True)
class SolverOptions:
    """Solver settings.

    Attributes
    ----------
    method : {"lbfgs", "ncg", "lbfgs_newton"}
    tol : float
        Relative energy change between iterations that stops the solve.
    force_tol : float
        Largest vertex force, relative to ``Y t h̄``, that stops the solve.
    max_iterations : int
        Per sub-step.
    substeps : int
        Follower-pressure re-linearisations per solve (1 when there is no follower load).
    history : int
        L-BFGS memory.
    escapes : int
        Saddle escapes allowed per solve (0 disables the stability test).
    deadline : float or None
        ``time.perf_counter()`` past which the solve raises :class:`growcli.mesh.OverBudget`
        (checked once per iteration: the run's ``limits.max_seconds``); None: no deadline.
    """

    method: str = "lbfgs"
    tol: float = 1e-9
    force_tol: float = 1e-6
    max_iterations: int = 5000
    substeps: int = 4
    history: int = 10
    escapes: int = 2
    deadline: float | None = None

    def __post_init__(self):
        if self.method not in METHODS:
            raise ValueError(f"solver method must be one of {', '.join(METHODS)}")
        if self.max_iterations < 1 or self.substeps < 1 or self.history < 1 or self.escapes < 0:
            raise ValueError("max_iterations, substeps and history must be >= 1, escapes >= 0")


@dataclass(frozen=True)
class SolveReport:
    """What one solve did."""

    iterations: int
    evaluations: int
    energy: float
    max_force: float
    stop: str
    seconds: float
    escapes: int = 0
    energy_seconds: float = 0.0  # of ``seconds``, inside energy + gradient evaluations
    #: the last stability test's lowest pencil eigenvalue (growcli/mechanics/stability.py; < 0: a
    #: saddle), None when no test ran (a capped solve, ``escapes: 0``)
    lowest_curvature: float | None = None
    probe_seconds: float = 0.0  # of ``seconds``, in the stability tests and the descents from saddles

    def as_dict(self) -> dict:
        return {"iterations": self.iterations, "evaluations": self.evaluations, "energy": self.energy,
                "max_force": self.max_force, "stop": self.stop, "escapes": self.escapes,
                "lowest_curvature": self.lowest_curvature, "seconds": self.seconds,
                "energy_seconds": self.energy_seconds, "probe_seconds": self.probe_seconds}


# ---------------------------------------------------------------------------------------------
# Preconditioner


def stiffness_matrix(obj: Objective) -> sp.csc_matrix:
    """``(n, n)`` constant SPD stiffness approximating the energy Hessian (one block per axis).

    The membrane's edge stiffnesses as a graph Laplacian (Liu, Bouaziz & Kavan 2017): edge ``e`` of
    face ``t`` contributes ``4 K_t[i,i] l̄_i²``, the Hessian of ``½ K s²`` along the edge at rest.
    Bending is left out: adding its bilaplacian changed no iteration count in the benchmarks but
    tripled the factor's fill. Attached vertices get a dominating diagonal so the preconditioned step
    leaves them put (plane and line vertices keep their own stiffness: the step is projected onto their
    plane or line); a tiny diagonal makes free-floating meshes definite.

    Measured alternatives, kept out: the anisotropic Gauss-Newton/projected-Newton ``(3n, 3n)``
    matrix cut iterations ~10x on a buckled disc, but SuperLU took seconds to factor it (fill 26M
    for 30k unknowns) and it misleads the solver at a flat start, where it leaves z soft.
    """
    A = _laplacian(obj.topo.E, edge_stiffness(obj), obj.topo.n_vertices)
    pairs = obj.pair_laplacian()  # ties join sheets the edge Laplacian leaves apart
    if pairs is not None:
        A = A + pairs
    return (A + sp.diags(attachment_diagonal(obj, float(A.diagonal().mean()) if A.shape[0] else 1.0))).tocsc()


def edge_stiffness(obj: Objective) -> np.ndarray:
    """``(k,)`` the Laplacian's edge weights: what the energy terms contribute
    (``EnergyTerm.edge_stiffness``; the membrane's stiffness along each edge at rest today)."""
    return obj.edge_stiffness()


def attachment_diagonal(obj: Objective, scale: float) -> np.ndarray:
    """``(n,)`` what the preconditioner adds to its diagonal, for a matrix whose mean diagonal is
    ``scale``: a dominating entry at pinned vertices and a tiny one everywhere (definiteness).

    Only pins get the dominating diagonal: a plane or line vertex must stay free to move along its
    plane or line (the step is projected onto those afterwards); a stiff diagonal there froze that
    motion too, and solves with plane constraints crawled to the iteration cap.
    """
    extra = np.full(obj.topo.n_vertices, 1e-9 * scale)
    extra[obj.attachments.pinned] += 1e6 * scale
    return extra


def _laplacian(E: np.ndarray, w: np.ndarray, n: int) -> sp.csr_matrix:
    i, j = E[:, 0], E[:, 1]
    W = sp.csr_matrix((np.concatenate([w, w]), (np.concatenate([i, j]), np.concatenate([j, i]))), shape=(n, n))
    return sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W


class Preconditioner:
    """``M⁻¹`` applied to ``(n, 3)`` arrays: the Cholesky-factorised :func:`stiffness_matrix`."""

    def __init__(self, obj: Objective):
        #: ``(n, n)`` the factorised matrix (the saddle test's metric, growcli/mechanics/stability.py)
        self.matrix = stiffness_matrix(obj)
        self.factor = cholesky.factor(self.matrix)

    def refresh(self, V: np.ndarray) -> None:
        """Follow the shape ``V``: a constant matrix has nothing to do."""

    def __call__(self, R: np.ndarray) -> np.ndarray:
        return self.factor.solve(R)


class NewtonPreconditioner(Preconditioner):
    """``A⁻¹`` applied to ``(n, 3)`` arrays, ``A = H + σ (M ⊗ I₃)``: the exact Hessian ``H`` of
    membrane + ``shell`` bending at the last :meth:`refresh` shape (:mod:`.hessian`; the dihedral
    forms contribute no bending block), blended with the constant stiffness ``M`` of
    :class:`Preconditioner` by the smallest ``σ`` of the ladder ``BLENDS`` that makes it factor.

    The blend keeps what a per-element PSD projection would remove, the compressive softening the
    slow buckling modes are made of. Load terms (pressure, contact, colliders, weight, foundation)
    are left to the L-BFGS pairs. ``M``'s own factor stays the saddle test's metric, and the
    preconditioner until the first refresh.
    """

    #: blend weights tried in turn, from one below the smallest that factored last time
    LUMP = False
    BLENDS = (1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1, 3e-1, 1.0)

    def __init__(self, obj: Objective):
        super().__init__(obj)
        self.obj = obj
        self.pattern = hessian.pattern(obj.topo)
        n = obj.topo.n_vertices
        base = sp.kron(self.matrix, sp.identity(3), format="csr")
        self._w = edge_stiffness(obj)
        pairs = obj.pair_laplacian()
        rest = self.matrix - _laplacian(obj.topo.E, self._w, n) - (0 if pairs is None else pairs)
        pins = np.repeat(rest.diagonal(), 3)
        # the attachment diagonal and the ties' exact (constant) Hessian, kept whole whatever σ
        self._pins = sp.diags(pins) + (0 if pairs is None else sp.kron(pairs, sp.identity(3), format="csr"))
        self._base = base - self._pins
        self._rung = 0
        self._supernodal = cholesky.Supernodal()  # one symbolic analysis for every refresh of this mesh
        self.hfactor: cholesky.Supernodal | None = None
        self.blend: float | None = None  # σ of the current factor
        self.refreshes = 0

    def refresh(self, V: np.ndarray) -> None:
        obj = self.obj
        shell_p = obj.bending if isinstance(obj.bending, ShellParams) else None
        H = hessian.elastic_hessian(V, obj.membrane, shell_p, self.pattern, lump=self.LUMP) + self._pins
        self.refreshes += 1
        for rung in range(self._first_rung(V), len(self.BLENDS)):
            if self._supernodal.refactor(H + self.BLENDS[rung] * self._base):
                self.hfactor, self._rung, self.blend = self._supernodal, rung, self.BLENDS[rung]
                return
        self.hfactor, self.blend = None, None  # not definite even at σ = 1: the constant stiffness

    def _first_rung(self, V: np.ndarray) -> int:
        """The rung to try first: one below the last that factored (the blend a solve needs falls as
        it buckles), and none above half the largest ratio of an edge's compressive geometric
        stiffness to its elastic one (σ at that ratio makes the membrane's Hessian definite; half of
        it factored on the shipped solves measured, a failed factor costs nearly a whole one)."""
        mp = self.obj.membrane
        e = V[mp.F[:, [2, 0, 1]]] - V[mp.F[:, [1, 2, 0]]]
        q = np.einsum("tij,tj->ti", mp.K, np.einsum("tij,tij->ti", e, e) - mp.rest_sq)
        qe = np.bincount(self.obj.topo.FE.ravel(), q.ravel(), len(self._w))
        ratio = float(np.max(-2.0 * qe / np.maximum(self._w, 1e-300), initial=0.0))
        guess = int(np.searchsorted(self.BLENDS, 0.5 * ratio, side="right")) - 1
        last = self._rung - 1 if self.refreshes > 1 else len(self.BLENDS)
        return max(min(guess, last), 0)

    def __call__(self, R: np.ndarray) -> np.ndarray:
        if self.hfactor is None:
            return self.factor.solve(R)
        return self.hfactor.solve(np.ascontiguousarray(R, dtype=np.float64).ravel()).reshape(R.shape)


def make_preconditioner(obj: Objective, method: str) -> Preconditioner:
    """The preconditioner ``method`` uses (NCG: the constant one, for the stability test only)."""
    return NewtonPreconditioner(obj) if method == "lbfgs_newton" else Preconditioner(obj)


# ---------------------------------------------------------------------------------------------
# Line search


@dataclass
class _Probe:
    alpha: float
    f: float
    d: float  # directional derivative
    V: np.ndarray
    G: np.ndarray


def _cubic_min(a, fa, da, b, fb, db):
    """Minimiser of the cubic interpolating two points with slopes, or ``None``."""
    d1 = da + db - 3.0 * (fa - fb) / (a - b)
    disc = d1 * d1 - da * db
    if disc < 0:
        return None
    d2 = np.copysign(np.sqrt(disc), b - a)
    denom = db - da + 2.0 * d2
    if denom == 0:
        return None
    return b - (b - a) * (db + d2 - d1) / denom


def line_search(fun, V, f0, G0, P, alpha0=1.0, c1=1e-4, c2=0.9, max_evals=25, eps_f=None):
    """Strong Wolfe line search (Nocedal & Wright, Alg. 3.5-3.6) along ``P``.

    Near convergence the sufficient-decrease test compares energies that differ by round-off; the
    approximate Wolfe condition (Hager & Zhang 2005) then accepts a point whose slope shows a
    decrease, so the search never stalls at machine precision. Returns ``None`` if no acceptable
    point exists within ``max_evals`` evaluations.

    Parameters
    ----------
    fun : callable
        ``V -> (E, G)``.
    V, G0, P : (n, 3) float64
        Start, gradient there and search direction (a descent direction).
    f0 : float
    eps_f : float
        Energy differences below this are round-off.

    Returns
    -------
    probe : _Probe or None
    evals : int
        Energy evaluations spent.
    """
    d0 = float(np.vdot(G0, P))
    if eps_f is None:
        eps_f = 1e-12 * abs(f0)

    evals = 0

    def probe(a):
        nonlocal evals
        evals += 1
        Vn = V + a * P
        f, G = fun(Vn)
        return _Probe(a, f, float(np.vdot(G, P)), Vn, G)

    def acceptable(p):
        if not np.isfinite(p.f):
            return False
        armijo = p.f <= f0 + c1 * p.alpha * d0
        approx = abs(p.f - f0) <= eps_f and p.d <= (1.0 - 2.0 * c1) * d0 and p.d >= c2 * d0
        return (armijo and abs(p.d) <= -c2 * d0) or approx

    def zoom(lo, hi):
        while evals < max_evals:
            a = _cubic_min(lo.alpha, lo.f, lo.d, hi.alpha, hi.f, hi.d)
            span = hi.alpha - lo.alpha
            # keep trial points well inside the bracket
            if a is None or not np.isfinite(a) or not (min(lo.alpha, hi.alpha) + 0.1 * abs(span)
                                                      <= a <= max(lo.alpha, hi.alpha) - 0.1 * abs(span)):
                a = lo.alpha + 0.5 * span
            p = probe(a)
            if acceptable(p):
                return p
            if not np.isfinite(p.f) or p.f > f0 + c1 * p.alpha * d0 or p.f >= lo.f:
                hi = p
            else:
                if p.d * span >= 0:
                    hi = lo
                lo = p
            if abs(hi.alpha - lo.alpha) <= 1e-16 * max(1.0, abs(lo.alpha)):
                break
        return lo if lo.alpha > 0 and lo.f < f0 else None

    start = _Probe(0.0, f0, d0, V, G0)
    prev = start
    a = alpha0
    while evals < max_evals:
        p = probe(a)
        if acceptable(p):
            return p, evals
        if not np.isfinite(p.f) or p.f > f0 + c1 * a * d0 or (prev.alpha > 0 and p.f >= prev.f):
            return zoom(prev, p), evals
        if p.d >= 0:
            return zoom(p, prev), evals
        prev = p
        a *= 2.0
    return None, evals


# ---------------------------------------------------------------------------------------------
# Minimisers


def _max_force(G: np.ndarray) -> float:
    return float(np.sqrt(_max_sq_norm(G))) if len(G) else 0.0


@nb.njit(cache=True)
def _max_sq_norm(G):
    # the row sums in the order numpy's einsum("ij,ij->i") takes them on (n, 3) rows (its SIMD
    # pairing), so the stop rules and NCG's first step see the same bits as the numpy form did
    best = 0.0
    for i in range(G.shape[0]):
        s = (G[i, 0] * G[i, 0] + G[i, 2] * G[i, 2]) + G[i, 1] * G[i, 1]
        if s > best or s != s:  # a NaN force must not read as converged
            best = s
    return best


def net_load_unpinned(obj: Objective) -> bool:
    """Whether a term's forces need not sum to zero (``EnergyTerm.sums_to_zero``: a weight,
    colliders, a foundation, an unbalanced follower load) while no pin holds the body's translation
    in the preconditioner."""
    return not len(obj.attachments.pinned) and not obj.sums_to_zero


def minimize(obj: Objective, V: np.ndarray, options: SolverOptions = SolverOptions(),
             precond: Preconditioner | None = None) -> tuple[np.ndarray, SolveReport]:
    """Minimise ``obj`` from ``V`` with the current linearisation (one sub-step).

    Parameters
    ----------
    obj : Objective
    V : (n, 3) float64
    options : SolverOptions
    precond : Preconditioner, optional
        Built from ``obj`` when needed and not given (L-BFGS only).

    Returns
    -------
    V : (n, 3) float64
    report : SolveReport
    """
    t0 = time.perf_counter()
    lbfgs = options.method != "ncg"
    if lbfgs and precond is None:
        precond = make_preconditioner(obj, options.method)
    t_energy = 0.0

    def fun(X):
        nonlocal t_energy
        t = time.perf_counter()
        out = obj(X)
        t_energy += time.perf_counter() - t
        return out

    f, G = fun(V)
    evals = 1
    since_refresh = 0
    fmax_stop = options.force_tol * obj.force_scale
    hist = _History(options.history, V.size) if lbfgs else None
    drifts = net_load_unpinned(obj)
    P_prev = None
    G_prev = None
    alpha = 1.0  # last accepted step (NCG's next initial guess)
    stop = "max_iterations"
    it = 0
    if _max_force(G) <= fmax_stop:
        stop = "force"
    else:
        for it in range(1, options.max_iterations + 1):
            if options.deadline is not None and time.perf_counter() > options.deadline:
                from ..mesh import OverBudget

                raise OverBudget(f"time budget exceeded inside the solve (limits.max_seconds), at iteration {it}")
            if lbfgs:
                if since_refresh % REFACTOR_EVERY == 0:  # the first iteration, then on schedule
                    precond.refresh(V)
                since_refresh += 1
                P = -_two_loop(G, hist, precond, obj)
            else:
                if P_prev is None:
                    P = -G
                else:
                    beta = max(0.0, float(np.vdot(G, G - G_prev)) / float(np.vdot(G_prev, G_prev)))
                    P = -G + beta * P_prev
            if float(np.vdot(P, G)) >= 0:  # not a descent direction: restart from steepest descent
                P = -G if not lbfgs else -obj.attachments.project(precond(G))
                if lbfgs:
                    hist.clear()
                    if since_refresh > 1:  # a stale Hessian: refactor here for the next ones
                        since_refresh = 0
                if float(np.vdot(P, G)) >= 0:
                    P = -G
            if lbfgs:
                alpha0 = 1.0
                if drifts:
                    # the net load's share of the step comes back through the translation mode,
                    # which only the 1e-9 diagonal holds: the first trial would carry the sheet
                    # ~1e9 too far, through a collider's far side (then the weight lowers the
                    # energy without bound); a first trial that drifts the sheet by one edge
                    # leaves the search to expand as far as the energy allows
                    drift = float(np.linalg.norm(P.mean(axis=0)))
                    if drift > obj.edge_scale:
                        alpha0 = obj.edge_scale / drift
            elif P_prev is None:
                # first NCG step: move the fastest vertex by a tenth of an edge
                alpha0 = 0.1 * obj.edge_scale / max(_max_force(P), 1e-300)
            else:
                # Nocedal & Wright (3.60): expect the same first-order change as last iteration
                alpha0 = alpha * float(np.vdot(G_prev, P_prev)) / float(np.vdot(G, P))
            res, n_ls = line_search(fun, V, f, G, P, alpha0=alpha0, c2=0.9 if lbfgs else 0.1,
                                    eps_f=1e-12 * abs(f) + obj.energy_floor * 1e-6)
            evals += n_ls
            if res is None:
                stop = "stalled"
                break
            alpha = res.alpha
            s = res.V - V
            y = res.G - G
            sy = float(np.vdot(s, y))
            if lbfgs and sy > 1e-300:
                hist.push(s, y, sy)
            f_old = f
            V, f, G_prev, G = res.V, res.f, G, res.G
            P_prev = P
            if _max_force(G) <= fmax_stop:
                stop = "force"
                break
            if abs(f_old - f) <= options.tol * max(abs(f), abs(f_old)) + obj.energy_floor:
                stop = "energy"
                break
    return V, SolveReport(iterations=it, evaluations=evals, energy=float(f), max_force=_max_force(G),
                          stop=stop, seconds=time.perf_counter() - t0, energy_seconds=t_energy)


class _History:
    """L-BFGS pairs ``(s, y)`` in a ring buffer of flat arrays, so the two-loop recursion runs in one
    compiled pass instead of dozens of temporary numpy arrays per iteration."""

    def __init__(self, m: int, size: int):
        self.S = np.empty((m, size))
        self.Y = np.empty((m, size))
        self.rho = np.empty(m)
        self.alpha = np.empty(m)
        self.count = 0
        self.head = 0  # slot of the next pair

    def clear(self) -> None:
        self.count = 0

    def push(self, s: np.ndarray, y: np.ndarray, sy: float) -> None:
        self.S[self.head] = s.ravel()
        self.Y[self.head] = y.ravel()
        self.rho[self.head] = 1.0 / sy
        self.head = (self.head + 1) % len(self.rho)
        self.count = min(self.count + 1, len(self.rho))

    def order(self) -> np.ndarray:
        """Slots from the oldest pair to the newest."""
        m = len(self.rho)
        return (self.head - self.count + np.arange(self.count)) % m


@nb.njit(cache=True)
def _two_loop_first(q, S, Y, rho, alpha, order):
    for j in range(order.shape[0] - 1, -1, -1):
        k = order[j]
        a = rho[k] * np.dot(S[k], q)
        alpha[k] = a
        q -= a * Y[k]


@nb.njit(cache=True)
def _two_loop_second(r, S, Y, rho, alpha, order):
    for j in range(order.shape[0]):
        k = order[j]
        b = rho[k] * np.dot(Y[k], r)
        r += (alpha[k] - b) * S[k]


def _two_loop(G, hist: _History, precond, obj):
    order = hist.order()
    q = G.ravel().copy()
    _two_loop_first(q, hist.S, hist.Y, hist.rho, hist.alpha, order)
    r = obj.attachments.project(precond(q.reshape(G.shape))).ravel()
    _two_loop_second(r, hist.S, hist.Y, hist.rho, hist.alpha, order)
    return obj.attachments.project(r.reshape(G.shape))


def solve(obj: Objective, V: np.ndarray, options: SolverOptions = SolverOptions(),
          rng: np.random.Generator | None = None, test: bool = True) -> tuple[np.ndarray, SolveReport]:
    """Quasi-static equilibrium of ``obj`` from ``V``, re-linearising follower loads per sub-step.

    After the last sub-step, a converged shape is tested for stability when ``test`` is set or the
    shape is flat (:func:`.stability.is_flat`: a flat sheet under compression is the saddle every
    sheet start meets, and leaving it late changes the buckle): if the energy's lowest
    curvature on the free directions is negative (:func:`.stability.lowest_mode`), the shape is a
    saddle; it is moved down along that direction and solved again (an escape, up to
    ``options.escapes`` times), and kept only if that lowers the energy. The test's start vectors and
    the escape's side are drawn from ``rng``, the run's ``stability`` stream (growcli/streams.py;
    default: that stream of seed 0), which nothing else draws from: results are deterministic, and
    what the test draws shifts no other consumer's stream.

    Returns the final shape and a report whose counts sum over the sub-steps and whose stop rule,
    energy and force are those of the last minimisation.
    """
    with threadpool_limits(1):  # the loop is sequential; BLAS threads only add overhead
        return _solve(obj, V, options, rng, test)


def _solve(obj, V, options, rng, test):
    t0 = time.perf_counter()
    # NCG never reads it: factorised for the stability test only if that runs
    precond = make_preconditioner(obj, options.method) if options.method != "ncg" else None
    substeps = options.substeps if obj.follows_shape else 1
    its = evals = escapes = 0
    t_energy = 0.0
    report = None
    for _ in range(substeps):
        obj.linearise(V)
        V, report = minimize(obj, V, options, precond)
        its += report.iterations
        evals += report.evaluations
        t_energy += report.energy_seconds
    probe_rng = stream(0, "stability") if rng is None else rng
    lowest = None
    t_probe = 0.0
    test = test or stability.is_flat(V)
    while test and options.escapes and report.stop != "max_iterations":
        t = time.perf_counter()
        precond = Preconditioner(obj) if precond is None else precond  # NCG solves test too
        f, G = obj(V)
        lowest, v, n_probe, _ = stability.lowest_mode(obj, V, G, precond, probe_rng)
        sign = 1.0 if probe_rng.random() < 0.5 else -1.0
        evals += n_probe + 1
        moved = None
        if lowest is not None and lowest < -stability.NOISE and escapes < options.escapes:
            moved, n_ls = stability.descend(obj, V, f, v, sign)
            evals += n_ls
        t_probe += time.perf_counter() - t
        if moved is None:
            break
        Vn, rep = minimize(obj, moved, options, precond)
        its += rep.iterations
        evals += rep.evaluations
        t_energy += rep.energy_seconds
        if not rep.energy < report.energy - (options.tol * abs(report.energy) + obj.energy_floor) * 10.0:
            break  # back where it was (or nowhere lower): keep the unperturbed result exactly
        escapes += 1
        V, report, lowest = Vn, rep, None  # None unless the new shape is tested (not when capped)
    return V, replace(report, iterations=its, evaluations=evals, escapes=escapes, lowest_curvature=lowest,
                      probe_seconds=t_probe, seconds=time.perf_counter() - t0, energy_seconds=t_energy)
