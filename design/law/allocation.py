"""The bounded thrust allocation of the onboard law: thrusts within limits whose wrench is
closest to the one asked for, as CasADi SX with an iteration count fixed at generation
(straight-line code per iteration, a bounded C loop over iterations).

The problem (rows of W scaled, :class:`BoundedAllocation`): minimise
J(f) = 1/2 |A f - b|^2 + rho/2 |f|^2 over lo <= f <= hi, A = diag(s) W, b = diag(s) w.
The ridge rho = 1e-10 (rows of unit norm) makes J strictly convex, so the optimum is
unique even where W has a null direction (the cascaded rows have one: the least-norm
thrusts among the optima), and moves it from the bounded least squares optimum by
O(rho). It can be far below single precision's eps because nothing is factorised in
single precision: the solves are formed in double at generation (:meth:`BoundedAllocation.table`).

With the thrusters of a set B fixed at their bounds v_B and the others (F) free, the
optimum over f_F is f_F = (A^T lam)_F with (A_F A_F^T + rho I) lam = b - A_B v_B (m rows);
the gradient of J at a fixed thruster i is rho (v_i - z_i), z = A^T lam. Hence z = K r,
K = A^T (A_F A_F^T + rho I)^-1 and r = b - A_B v_B, gives both the subspace optimum and
the multipliers: a thruster at its lower limit wants to come free when z_i > lo_i, one
at its upper limit when z_i < hi_i. K depends on the set only: 2^n matrices, formed in
double at generation (:meth:`BoundedAllocation.table`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from aerobat.symbolic.linalg import ldl_solve

#: the ridge of the scaled least squares (rows of unit norm; module docstring)
RIDGE = 1e-10
#: a fixed thruster is released only when its multiplier, in newtons of z_i past the
#: bound, exceeds this fraction of its range (single-precision noise stays below it)
RELEASE_TOLERANCE = 1e-5
#: the largest entry of the scaled wrench (rows of unit norm: about N and N m) taken as a
#: request; beyond it, or not finite, the wrench is corrupted (``initial``'s ok = 0, the
#: caller's fallback). The thrusters reach at most |f|_2 <= |max(|lo|, |hi|)|_2 in every
#: scaled row (0.72 N on the paper's layout), so a request 10^6 times beyond is no flight
#: command; and in single precision the table's rows of the fixed thrusters hold entries
#: of 1/rho = 1e10, so K r stays below 1e17 here, where a wrench of 1e27 overflowed it to
#: infinity: the steps then ran on NaN, all n of them, and ended at lo without the
#: fallback's status bit
WRENCH_LIMIT = 1e6


@dataclass(frozen=True)
class BoundedAllocation:
    """Thrusts f within [lo, hi] with W f close to w (module docstring): a primal
    active-set method on the ridge-regularised, row-scaled least squares.

    - :meth:`initial` (w -> f_0, free_0, w_s, done_0, ok): the rows of W scaled to unit norm
      (forces and moments then weigh alike and the Gram matrix is well conditioned in
      single precision), times ``weights`` (a soft row: a small weight); the unconstrained
      optimum (one constant matrix, precomputed: no division), clipped; the clipped
      thrusters start fixed at their bound (one exactly at a bound starts free, at it).
      ``done_0`` when nothing was clipped (the
      unconstrained optimum is the answer); ``ok`` when every scaled entry of the wrench is
      within :data:`WRENCH_LIMIT` (finite, and a request). A wrench that is not gives
      ``done_0`` (no step needed) and thrusts within the limits
      (the clip gives lo for NaN), which the caller replaces by its fallback: it is not
      replaced by zero here (a select per entry of w_s and of the optimum in the C).
    - :meth:`step` (f, free, w_s, K -> f, free, done): one iteration of the active-set
      method. Solve with the current set: z = K r, K = :meth:`solve_gain` of the set (the
      firmware reads it from :meth:`table`, precomputed for the 2^n sets: no division;
      the Python law computes it from the set, m LDL^T solves). If a free thruster's
      optimum is beyond a limit, move from f towards the optimum until the first thruster
      reaches its limit (one division: the ratio test compares candidates by
      cross-multiplication) and fix that one. Otherwise take the optimum, and release the
      fixed thruster whose multiplier is the largest of wrong sign; if there is none,
      ``done``: f is the optimum (KKT conditions hold). f stays within the limits after
      every step, J never increases, and a ``done`` step leaves f and the set unchanged.
    - :meth:`__call__`: ``initial`` then ``iterations`` steps (default n, the number of
      thrusters).

    Iteration bound: :attr:`iterations` = n steps after the initial clip. The firmware
    runs the step in a C loop that stops at ``done`` or after n steps, the Python law runs
    all n (a step after ``done`` changes nothing), so both compute the same thrusts. The
    bound is not a theorem (an active-set method terminates, in general after more steps
    than variables): on the paper's layout the 2,000 random wrenches of
    tests/design/test_law.py (thrusts drawn up to 30 % beyond the limits) need at most 5
    steps, the test checks that they reach the exact optimum within n, and 20,000 more
    (half of them drawn down to 30 % below the lower limits too) never needed more than 6
    (three of the cascaded rows' needed 6). Should a wrench need more, the thrusts after n steps are
    still within limits and J is no larger than at the clipped unconstrained optimum.
    """

    W: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    weights: np.ndarray | None = None

    @property
    def scale(self) -> np.ndarray:
        s = 1.0 / np.linalg.norm(self.W, axis=1)
        return s * np.asarray(self.weights, float) if self.weights is not None else s

    @property
    def A(self) -> np.ndarray:
        """The scaled rows diag(s) W."""
        return np.asarray(self.W, float) * self.scale[:, None]

    @property
    def iterations(self) -> int:
        """The bound on the active-set steps: the number of thrusters."""
        return int(np.asarray(self.W).shape[1])

    def solve_gain(self, free: Any) -> Any:
        """K(F) = A^T (A_F A_F^T + rho I)^-1 (n x m) for the free set F (0/1 entries
        ``free``): z = K r. An SX expression of ``free`` (m LDL^T solves) when ``free`` is
        symbolic, its value for a NumPy 0/1 vector; the firmware reads it from
        :meth:`table`. Stored as K, not as the inverse: with fewer free thrusters than rows
        the inverse has eigenvalues 1/rho that cancel in the free rows of A^T M, which
        single precision cannot do (the rows of K of the free thrusters stay of the order
        of 1/sigma(A_F))."""
        A = self.A
        nr, n = A.shape
        if isinstance(free, np.ndarray):
            return A.T @ np.linalg.inv((A * free) @ A.T + RIDGE * np.eye(nr))
        G: Any = ca.SX(RIDGE * np.eye(nr))
        for k in range(n):
            G = G + free[k] * ca.DM(np.outer(A[:, k], A[:, k]))
        M = ca.horzcat(*[ldl_solve(G, ca.DM.eye(nr)[:, j]) for j in range(nr)])
        return ca.DM(A.T) @ M

    def table(self) -> np.ndarray:
        """(2^n, n m): :meth:`solve_gain` for every free set, row by row (:func:`flat`);
        row k is the set whose bit j (value 2^j) says thruster j is free. The step reads
        all n rows of K: the fixed thrusters' rows give their multipliers (the release
        test). With fewer free thrusters than rows those rows hold the 1/rho eigenvalues,
        A_B^T (r - A_F z_F) / rho in exact arithmetic, but the residual form multiplies
        the error of z_F by 1/rho and fails where a fixed column lies in the span of the
        free ones (docs/codegen.md, "Cost")."""
        n = self.iterations
        rows = []
        for k in range(2**n):
            free = np.array([(k >> j) & 1 for j in range(n)], float)
            rows.append(flat(self.solve_gain(free)))
        return np.array(rows)

    def unconstrained(self) -> np.ndarray:
        """P with f = P b the unconstrained optimum: A^T (A A^T + rho I)^-1 (n x m)."""
        A = self.A
        return A.T @ np.linalg.inv(A @ A.T + RIDGE * np.eye(A.shape[0]))

    def initial(self, w: Any) -> tuple[Any, Any, Any, Any, Any]:
        nr = self.A.shape[0]
        ws = w * ca.DM(self.scale)
        # flags combined by products and sums (exact for 0/1: see step); |x| < limit is
        # false for NaN too
        ok: Any = ca.fabs(ws[0]) < WRENCH_LIMIT
        for k in range(1, nr):
            ok = ok * (ca.fabs(ws[k]) < WRENCH_LIMIT)
        lo, hi = ca.DM(self.lo), ca.DM(self.hi)
        z = ca.DM(self.unconstrained()) @ ws
        f = ca.fmin(ca.fmax(z, lo), hi)
        free = f == z  # within the limits (one comparison, not two; one at a bound exactly is free there)
        n = self.iterations
        n_free: Any = free[0]
        for k in range(1, n):
            n_free = n_free + free[k]
        done = 1 - ok * (n_free < n - 0.5)  # not ok, or every thruster free
        return f, free, ws, done, ok

    def solve(self, f: Any, free: Any, ws: Any, m: Any) -> tuple[Any, Any, Any]:
        """The first part of :meth:`step`: (d, c, viol) with d = z - f (z = K r the
        subspace optimum and the multipliers, ``m`` :meth:`solve_gain` of ``free`` row by
        row, :func:`flat`), c the clip of f + free d and viol 1 when a free thruster's
        optimum is beyond a limit. Then :meth:`block` (viol) or :meth:`release` (not
        viol), the two halves of the rest of the step."""
        A = self.A
        nr, n = A.shape
        lo, hi = ca.DM(self.lo), ca.DM(self.hi)
        r = ws - ca.DM(A) @ ((1 - free) * f)
        z = ca.vertcat(*[ca.dot(ca.vertcat(*[m[k * nr + j] for j in range(nr)]), r) for k in range(n)])
        # written with products of 0/1 flags and fmin/fmax where CasADi's if_else (four
        # operations, two of them selects) is not needed, and without index bookkeeping:
        # fewer operations, fewer comparisons (each a compare, a flag transfer and a select
        # in single-precision C)
        d = z - f
        zf = f + free * d  # the subspace optimum (fixed thrusters stay)
        c = ca.fmin(ca.fmax(zf, lo), hi)  # its clip
        # the flags (0/1) combine by products and sums, exact, without the compares of
        # CasADi's logic_and/or/not (each a compare with zero, a flag transfer and a select
        # in single-precision C): and = product, not = 1 - x, or = sum > 0.5
        n_out: Any = c[0] != zf[0]
        for k in range(1, n):
            n_out = n_out + (c[k] != zf[k])
        return d, c, n_out > 0.5

    def block(self, f: Any, free: Any, d: Any, c: Any) -> tuple[Any, Any]:
        """The step when a free thruster's optimum is beyond a limit (:meth:`solve`'s viol):
        (f_next, free_next), from f towards the optimum until the first thruster reaches
        its limit, that one fixed."""
        n = self.iterations
        lo, hi = ca.DM(self.lo), ca.DM(self.hi)
        p = free * d  # from f to the subspace optimum
        zf = f + p
        out = [c[k] != zf[k] for k in range(n)]  # beyond a limit
        # ratio test: the largest alpha <= 1 with f + alpha p within the limits, the
        # smallest num_k / den_k = |c_k - f_k| / |p_k| (1 for a thruster within its limits,
        # 0 / 0 never taken for a fixed one), compared by cross-multiplication; the
        # selection t a + (1 - t) b with a 0/1 flag t copies a or b exactly (x 1 = x,
        # x 0 = 0 and x + 0 = x for finite x)
        nums = [ca.fabs(c[k] - f[k]) for k in range(n)]
        dens = [ca.fabs(p[k]) for k in range(n)]
        num: Any = ca.SX(1)
        den: Any = ca.SX(1)
        for k in range(n):
            take = nums[k] * den < num * dens[k]
            keep = 1 - take
            num, den = take * nums[k] + keep * num, take * dens[k] + keep * den
        alpha = num / den
        f_next = ca.SX.zeros(n)
        free_next = ca.SX.zeros(n)
        for k in range(n):
            hit = out[k] * (nums[k] * den <= num * dens[k])  # a blocking thruster
            # a blocking thruster exactly at its limit: f + alpha p + p is beyond zf = f + p
            # (rounding is monotone), which is beyond the limit, so the clip gives c_k
            f_next[k] = ca.fmin(ca.fmax(f[k] + alpha * p[k] + hit * p[k], lo[k]), hi[k])
            free_next[k] = free[k] - hit
        return f_next, free_next

    def release_test(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(side, slope, tol) of the release test, per thruster, in double: a fixed
        thruster k is exactly at a bound, so side_k - slope_k f_k = (lo + hi - 2 f_k) /
        (hi - lo) is +1 at the lower, -1 at the upper one (to rounding), and its distance
        inside its range is that times z_k - f_k; it is released past tol_k
        (:data:`RELEASE_TOLERANCE` of its range). :meth:`release` and the firmware's C
        (codegen/allocation_c.py) take these same numbers."""
        lo, hi = np.asarray(self.lo, float), np.asarray(self.hi, float)
        inv_range = 1 / (hi - lo)
        return (lo + hi) * inv_range, 2 * inv_range, RELEASE_TOLERANCE * (hi - lo)

    def release(self, f: Any, free: Any, d: Any) -> tuple[Any, Any]:
        """The step when the subspace optimum is within the limits (not :meth:`solve`'s
        viol): f_next is that optimum (:meth:`solve`'s c, equal to f + free d then);
        (free_next, release_any): the fixed thruster whose multiplier is the largest of
        wrong sign released, if there is one (else the step is ``done``)."""
        n = self.iterations
        # release: the fixed thruster whose z is the farthest inside its range (its
        # multiplier rho (f_k - z_k) of the wrong sign), past a tolerance (release_test)
        side, slope, tol = self.release_test()
        wrong = [(1 - free[k]) * ((side[k] - slope[k] * f[k]) * d[k] - tol[k]) for k in range(n)]
        best: Any = wrong[0]
        for k in range(1, n):
            best = ca.fmax(best, wrong[k])
        release_any = best > 0
        free_next = ca.vertcat(*[free[k] + release_any * (wrong[k] >= best) for k in range(n)])
        return free_next, release_any

    def step(self, f: Any, free: Any, ws: Any, m: Any) -> tuple[Any, Any, Any]:
        """One active-set step (class docstring; ``m``: :meth:`solve_gain` of ``free``, row
        by row, :func:`flat`): :meth:`solve`, then :meth:`block` or :meth:`release`,
        selected on viol (the firmware's C, codegen/allocation_c.py, branches instead and
        computes only what the branch taken reads)."""
        d, c, viol = self.solve(f, free, ws, m)
        f_block, free_block = self.block(f, free, d, c)
        free_release, release_any = self.release(f, free, d)
        f_next = ca.if_else(viol, f_block, c)
        free_next = ca.if_else(viol, free_block, free_release)
        done = (1 - viol) * (1 - release_any)
        return f_next, free_next, done

    def __call__(self, w: Any, iterations: int | None = None) -> Any:
        f, free, ws, _, _ = self.initial(w)
        for _ in range(self.iterations if iterations is None else iterations):
            f, free, _ = self.step(f, free, ws, flat(self.solve_gain(free)))
        return f


def flat(K: Any) -> Any:
    """The entries of K row by row (a column; NumPy in, NumPy out)."""
    entries = [K[i, j] for i in range(K.shape[0]) for j in range(K.shape[1])]
    return np.array(entries, float) if isinstance(K, np.ndarray) else ca.vertcat(*entries)


def allocate_bounded(
    W: np.ndarray,
    w: Any,
    lo: np.ndarray,
    hi: np.ndarray,
    weights: np.ndarray | None = None,
    iterations: int | None = None,
) -> Any:
    """:class:`BoundedAllocation` in one SX expression (``iterations``: default its bound,
    the number of thrusters)."""
    return BoundedAllocation(np.asarray(W, float), np.asarray(lo), np.asarray(hi), weights)(w, iterations)
