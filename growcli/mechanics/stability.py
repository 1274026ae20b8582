"""Stability of a converged shape: the lowest curvature of the energy, and leaving a saddle.

The minimiser stops wherever the gradient vanishes, and symmetric states (a flat compressed sheet,
a dome that wants to be a cylinder) are equilibria whose gradient vanishes exactly. What tells a
minimum from a saddle is the Hessian's lowest eigenvalue on the free directions. It is estimated
here without assembling the Hessian: products ``H v`` by forward differences of the gradient, fed
to preconditioned LOBPCG (Knyazev 2001) on the pencil ``(H, M)``, ``M`` the solver's constant
membrane stiffness (growcli/mechanics/solver.py, :func:`~.solver.stiffness_matrix`). ``M`` is
positive definite, so by Sylvester's law of inertia the pencil has a negative eigenvalue exactly
when ``H`` has; its Cholesky factor (already there for L-BFGS) is the preconditioner, which makes
the ill-conditioned membrane/bending spectrum of ``H`` a well-conditioned one: a saddle shows
within a few iterations (plain Lanczos on ``H`` needs ``~√cond(H)``, thousands).

Free directions: attached vertices' gradients are projected (growcli/mechanics/constraints.py), so
``H`` is zero on their blocked directions; those directions get ``M``'s own diagonal instead, which
puts them at the pencil's eigenvalue ~1, far above the soft modes. The rigid motions
the attachments leave free (all six on an unattached body) are zero modes (up to the pre-stress)
and are projected out of every block, or they would sit at the bottom and hide a small negative
mode. docs/engine.md ("Symmetry breaking and saddles") has the measurements behind the constants.
"""

from __future__ import annotations


import numpy as np

from .objective import Objective

#: finite-difference step of ``H v``: the largest vertex displacement, relative to the mean edge
#: (on the domed disc's saddle mode the pencil's Rayleigh quotient by central differences agrees to
#: 6 digits for steps from 10⁻⁴ to 10⁻⁸, to 3 at 10⁻²; forward differences at 10⁻⁶ agree to 7)
FD_STEP = 1e-6
#: pencil eigenvalues above ``-NOISE`` count as zero: the rigid modes, linearised, reach −3·10⁻⁷
#: under the domed disc's pre-stress (dense Hessian), and a saddle worth leaving is far below
#: (−5.8·10⁻⁴ there)
NOISE = 1e-6
#: LOBPCG's limits (:func:`lowest_mode`): block size and iterations (the domed disc needs 3 under
#: ``shell``, 2 under ``hinge``)
BLOCK = 2
MAX_ITERATIONS = 8
#: a shape whose smallest principal extent is below this fraction of its largest is flat
#: (:func:`is_flat`): the per-step noise (10⁻⁴ of an edge on ``rim_leaf``) is ~10⁻⁶ of a disc's
#: extent, and a sheet that has buckled is out of plane by a good fraction of an edge
FLAT = 1e-3


def is_flat(V: np.ndarray) -> bool:
    """Whether ``V : (n, 3)`` lies in a plane to within ``FLAT`` of its largest extent (a flat
    sheet, perturbed by the solver's seeded noise only)."""
    X = V - V.mean(axis=0)
    s = np.linalg.svd(X, compute_uv=False)  # (3,) principal extents, largest first
    return bool(s[-1] <= FLAT * s[0])


def rigid_modes(V: np.ndarray, obj: Objective) -> np.ndarray:
    """``(3n, r)`` orthonormal rigid motions (3 translations, 3 rotations about the centroid) that
    the attachments leave free; ``r = 6`` for an unattached body, fewer (often 0) when held."""
    n = len(V)
    X = V - V.mean(axis=0)
    modes = []
    for a in range(3):
        t = np.zeros((n, 3))
        t[:, a] = 1.0
        e = np.zeros(3)
        e[a] = 1.0
        modes += [t, np.cross(e, X)]
    held = len(obj.attachments.vertices) > 0
    keep = [m.ravel() for m in modes if not held or
            np.abs(obj.attachments.project(m.copy()) - m).max() <= 1e-12 * max(float(np.abs(m).max()), 1e-300)]
    if not keep:
        return np.zeros((3 * n, 0))
    Q, R = np.linalg.qr(np.array(keep).T)
    return Q[:, np.abs(np.diag(R)) > 1e-10 * np.abs(R).max()]


class Hessian:
    """``H v`` on the free directions by forward differences of ``obj``'s gradient ``G`` at ``V``,
    plus ``stiff · (v − P v)`` on the blocked ones (``P`` the attachment projector, ``stiff : (n, 1)``
    ``M``'s diagonal, so the pencil puts them at ~1, far above the soft modes); ``v : (3n,)``.

    The step moves the fastest vertex by ``FD_STEP`` mean edges: far below the scales on which the
    energy is not quadratic (an edge for bending, a strain of 10⁻³ for the membrane: the truncation
    error is ~``FD_STEP`` of the membrane stiffness) and far above the one at which the gradient's
    round-off (~10⁻¹⁶ of its terms, over a step of 10⁻⁶) matters. Forward differences halve the cost
    of central ones at no loss here: at 10⁻⁶ both give the same Rayleigh quotient to 7 digits."""

    def __init__(self, obj: Objective, V: np.ndarray, G: np.ndarray, stiff: np.ndarray):
        self.obj, self.V, self.G, self.stiff = obj, V, G, stiff
        self.evaluations = 0

    def matvec(self, v: np.ndarray) -> np.ndarray:
        v = np.asarray(v, dtype=np.float64).reshape(self.V.shape)
        Pv = self.obj.attachments.project(v.copy())
        big = float(np.abs(Pv).max())
        out = self.stiff * (v - Pv)
        if big > 0:
            h = FD_STEP * self.obj.edge_scale / big
            _, Gh = self.obj(self.V + h * Pv)
            self.evaluations += 1
            out += (Gh - self.G) / h
        return out.ravel()


def start_block(V: np.ndarray, F: np.ndarray, precond, rng: np.random.Generator) -> np.ndarray:
    """``(3n, 6)`` LOBPCG's start: the near-isometric modes of a shallow cap with 2 and 3 waves
    round it (cosine and sine each, below), the normal displacement ``(u² + v²) N`` (``u, v`` the
    centred positions along the shape's two most spread principal axes, scaled to 1: a flat
    sheet's axisymmetric buckle) and one seeded noise vector smoothed by ``M⁻¹``, so a mode
    orthogonal to them is not missed.

    A dome leaves its symmetric state by an inextensional mode. On a shallow cap
    ``w = κ (u² + v²) / 2`` (``κ`` the mean of the fitted quadratic's curvatures) a harmonic normal
    field ``φ = Re zᵐ`` (``z = u + iv``) stretches the surface by ``κ φ`` to first order, cancelled
    by the tangential field ``κ ((Re, Im) zᵐ⁺¹/(m+1) − (u, v) φ)`` (the shallow-shell strain
    ``sym ∇u_t + κ sym((u, v) ⊗ ∇φ)`` is then zero). Measured on the domed disc of
    tests/test_solver.py under the ``shell`` form: the dense Hessian's lowest mode has 3 waves
    (pencil eigenvalue −5.7·10⁻⁴, the 2-wave pair next at −4.4·10⁻⁴); the former start (``u² N``,
    ``v² N``, ``w² N``, normal fields only) began at +4.4·10⁻³ and needed 8 iterations to go
    negative, the 2-wave mode alone is at +8.3·10⁻² without its tangential part and +3.2·10⁻² with."""
    from ..mesh import vertex_normals

    N = vertex_normals(V, F)
    X = V - V.mean(axis=0)
    _, axes = np.linalg.eigh(X.T @ X)
    frame = axes[:, ::-1]  # u, v the most spread, w the normal axis of a shallow shape
    U = X @ frame
    U /= max(float(np.abs(U).max()), 1e-300)
    u, v, w = U.T
    fit = np.linalg.lstsq(np.c_[u * u, u * v, v * v, u, v, np.ones_like(u)], w, rcond=None)[0]
    kappa = float(fit[0] + fit[2])
    z = u + 1j * v
    cols = []
    for m in (2, 3):
        for rot in (1.0, -1j):  # cosine and sine
            phi = (rot * z ** m).real
            g = rot * z ** (m + 1) / (m + 1)
            local = np.c_[kappa * (g.real - u * phi), kappa * (g.imag - v * phi), phi]
            cols.append((local @ frame.T).ravel())
    cols.append(((u * u + v * v)[:, None] * N).ravel())
    noise = precond.factor.solve(rng.standard_normal(V.shape)).ravel()
    return np.column_stack([*cols, noise])


def lowest_mode(obj: Objective, V: np.ndarray, G: np.ndarray, precond, rng: np.random.Generator,
                max_iterations: int = MAX_ITERATIONS) -> tuple[float | None, np.ndarray, int, list[float]]:
    """The lowest eigenpair of the pencil ``(H, M)`` at ``V``, a converged shape (LOBPCG).

    LOBPCG (Knyazev 2001) with a block of 2, started from the Rayleigh–Ritz pairs of
    :func:`start_block`, in the subspace orthogonal to the rigid motions (:func:`rigid_modes`). It
    stops as soon as the lowest Ritz value is below ``-NOISE`` (a saddle: its vector is already a
    direction of negative curvature); or when, still positive, it would not reach zero within the
    iterations left if it kept falling at its last iteration's rate (a minimum, or a saddle too far
    to find on this budget: on the domed disc of tests/test_solver.py they go 27, 3.8, 0.67,
    −0.31 ·10⁻³ under ``shell`` (9.3, 0.99, −0.08 ·10⁻³ under ``hinge``), and slow down on stable
    shapes, the demo's sphere 0.51, 0.35, 0.30); or after ``max_iterations``. Own code rather than scipy's
    ``lobpcg``, which has no early stop and whose dense bookkeeping took 3x the energy
    evaluations' time on a 1.4k-vertex sphere.

    Parameters
    ----------
    obj : Objective
    V, G : (n, 3) float64
        The shape and its (projected) gradient.
    precond : growcli.mechanics.solver.Preconditioner
        ``M`` and its factor.
    rng : numpy.random.Generator
        Seeds the start block's noise vector.
    max_iterations : int

    Returns
    -------
    mu : float or None
        Lowest eigenvalue estimate, dimensionless (energy curvature over membrane stiffness), the
        Rayleigh quotient of ``v``; None when there is no verdict (a mesh too small for the block).
    v : (n, 3) float64
        Its direction, unit Euclidean norm, on the free directions, orthogonal to the rigid motions.
    evaluations : int
    history : list of float
        The lowest Ritz value after the start and each iteration.
    """
    n = len(V)
    A = precond.matrix
    H = Hessian(obj, V, G, A.diagonal()[:, None])
    Y = rigid_modes(V, obj)

    def constrain(Z):
        return Z - Y @ (Y.T @ Z) if Y.shape[1] else Z

    def apply_h(Z):
        return np.column_stack([H.matvec(z) for z in Z.T])

    # (3n, k) blocks of raveled (n, 3) rows are (n, 3k) matrices: one sparse product / solve each
    def apply_b(Z):
        return (A @ Z.reshape(n, -1)).reshape(Z.shape)

    def apply_t(Z):
        return precond.factor.solve(Z.reshape(n, -1)).reshape(Z.shape)

    def rayleigh_ritz(S, HS, BS):
        """B-orthonormalise the basis ``S`` (dropping dependent directions) and return the Ritz
        values, and the coefficients of the Ritz vectors in ``S``."""
        g = S.T @ BS
        w, U = np.linalg.eigh(0.5 * (g + g.T))
        keep = w > 1e-12 * max(float(w.max()), 1e-300)
        C = U[:, keep] / np.sqrt(w[keep])
        a = C.T @ (S.T @ HS) @ C
        theta, c = np.linalg.eigh(0.5 * (a + a.T))
        return theta, C @ c

    X = constrain(start_block(V, obj.topo.F, precond, rng))
    if X.shape[0] - Y.shape[1] < 20:  # too few free directions for a block method
        return None, np.zeros_like(V), 0, []
    HX, BX = apply_h(X), apply_b(X)
    theta, coef = rayleigh_ritz(X, HX, BX)
    k = min(BLOCK, len(theta))
    X, HX, BX = X @ coef[:, :k], HX @ coef[:, :k], BX @ coef[:, :k]
    theta = theta[:k]
    P = HP = BP = None
    history = [float(theta[0])]
    for _ in range(max_iterations):
        if history[-1] < -NOISE:
            break
        left = max_iterations + 1 - len(history)
        if len(history) > 1 and history[-1] - left * (history[-2] - history[-1]) > 0:
            break  # at its last rate of descent the Ritz value would not reach zero in time
        W = constrain(apply_t(HX - BX * theta))
        # H and B applied to the new directions only: those of X and P follow by linearity
        S = np.hstack([X, W] + ([P] if P is not None else []))
        HS = np.hstack([HX, apply_h(W)] + ([HP] if HP is not None else []))
        BS = np.hstack([BX, apply_b(W)] + ([BP] if BP is not None else []))
        theta, coef = rayleigh_ritz(S, HS, BS)
        coef, theta = coef[:, :k], theta[:k]
        X, HX, BX = S @ coef, HS @ coef, BS @ coef
        P, HP, BP = S[:, k:] @ coef[k:], HS[:, k:] @ coef[k:], BS[:, k:] @ coef[k:]
        history.append(float(theta[0]))
    v = obj.attachments.project(X[:, 0].reshape(n, 3).copy())
    nv = float(np.linalg.norm(v))
    if not nv > 0 or not np.isfinite(history[-1]):
        return None, np.zeros_like(V), H.evaluations, history
    return history[-1], v / nv, H.evaluations, history


def descend(obj: Objective, V: np.ndarray, f: float, v: np.ndarray, sign: float,
            max_evals: int = 16) -> tuple[np.ndarray | None, int]:
    """The lowest-energy point found along ``±v`` from ``V`` (energy ``f``), or ``None``.

    The first trial moves the fastest vertex by a tenth of an edge along ``sign · v``; the search
    doubles the step while the energy falls, and halves it while the first trial does not lower the
    energy; if no trial on that side does, it tries the other side once. ``v`` is a direction of
    negative curvature at a point of zero gradient, so the energy falls on both sides in exact
    arithmetic; the seeded sign picks between the two mirror buckles.

    Returns
    -------
    V : (n, 3) float64 or None
    evaluations : int
    """
    s0 = 0.1 * obj.edge_scale / max(float(np.abs(v).max()), 1e-300)
    evals = 0
    for side in (sign, -sign):
        best_s, best_f = 0.0, f
        s = side * s0
        while evals < max_evals:
            e = obj(V + s * v)[0]
            evals += 1
            if np.isfinite(e) and e < best_f:
                best_s, best_f = s, e
                s *= 2.0
            elif best_s == 0.0 and abs(s) > s0 / 64:
                s *= 0.25
            else:
                break
        if best_s != 0.0:
            return V + best_s * v, evals
    return None, evals
