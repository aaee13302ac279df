"""The observer LMIs per channel (docs/observer.md): synthesis in continuous time
(attractive ellipsoid, pole region, alpha found by a line search) and at the firmware's
sample time, the analysis of given gains, and the LMI decay rate; every answer is
re-checked by :mod:`aerobat.design.certificate`, never trusted on its solver status.

Numerics: every LMI is solved in scaled units (the module docstring of
:mod:`aerobat.design.observer`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import cvxpy as cp
import numpy as np

from aerobat.design.observer import (
    C1,
    CHAIN,
    E3,
    Certificate,
    ChannelSpec,
    ObserverGains,
    Solver,
    SynthesisError,
    discretize,
    gao_noise_gains,
)
from aerobat.design.spec import DesignSpec


def _solve(prob: cp.Problem, solver: Solver) -> str:
    """Solve with ``solver``; a solver error is a failed point of the line search (the
    synthesis falls back to SCS only when every point fails; every answer is re-checked by
    :mod:`aerobat.design.certificate`, never trusted on its status)."""
    try:
        opts = {"eps": 1e-7, "max_iters": 20000} if solver is Solver.SCS else {}
        prob.solve(solver=solver.value, **opts)
        return str(prob.status)
    except cp.error.SolverError as exc:
        return f"solver error: {exc}"


def line_search(f, lo: float, hi: float, n_grid: int = 6, n_refine: int = 5) -> float:
    """Minimise f over [lo, hi] (log scale): a coarse grid, then golden-section refinement
    around the best grid point. f returns inf where infeasible; returns the best argument."""
    grid = np.geomspace(lo, hi, n_grid)
    vals = [f(x) for x in grid]
    k = int(np.argmin(vals))
    if not np.isfinite(vals[k]):
        return float(grid[k])
    a = np.log(grid[max(k - 1, 0)])
    b = np.log(grid[min(k + 1, n_grid - 1)])
    g = (np.sqrt(5) - 1) / 2
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = f(np.exp(c)), f(np.exp(d))
    for _ in range(n_refine):
        if fc < fd:
            b, d, fd = d, c, fc
            c = b - g * (b - a)
            fc = f(np.exp(c))
        else:
            a, c, fc = c, d, fd
            d = a + g * (b - a)
            fd = f(np.exp(d))
    cands = [(vals[k], grid[k]), (fc, np.exp(c)), (fd, np.exp(d))]
    return float(min(cands)[1])


def _sweep(
    prob: cp.Problem,
    param: cp.Parameter,
    gamma: cp.Variable,
    P: cp.Variable,
    Y: cp.Variable | None,
    solver: Solver,
    points: Any,
    search: tuple[float, float, Callable[[float], float]],
) -> tuple[list[tuple[float, float, np.ndarray, np.ndarray | None, str]], list[str]]:
    """Solve ``prob`` for values of ``param``: the given ``points``, or a :func:`line_search`
    of x over (lo, hi) with param = to_param(x). Returns every solution (gamma, param, P,
    Y, status), best (smallest gamma) first, and every solver status."""
    statuses: list[str] = []
    results: list[tuple[float, float, np.ndarray, np.ndarray | None, str]] = []

    def objective(value: float) -> float:
        param.value = float(value)
        status = _solve(prob, solver)
        statuses.append(status)
        if status in ("optimal", "optimal_inaccurate") and gamma.value is not None:
            y = None if Y is None else np.array(Y.value)
            results.append((float(gamma.value), float(value), np.array(P.value), y, status))
            return float(gamma.value)
        return np.inf

    if points is None:
        lo, hi, to_param = search
        line_search(lambda x: objective(to_param(x)), lo, hi)
    else:
        for v in points:
            objective(float(v))
    return sorted(results, key=lambda r: r[0]), statuses


def _identity(x: float) -> float:
    return x


def _errored(status_list: list[str]) -> bool:
    """Did the solver error out at some point (rather than find it infeasible)?"""
    return any(st.startswith("solver error") for st in status_list)


def _sym(M: cp.Expression) -> cp.Expression:
    return 0.5 * (M + M.T)


def synthesize_continuous(
    spec: ChannelSpec,
    solver: Solver = Solver.CLARABEL,
    alphas: np.ndarray | None = None,
    eps: float = 1e-7,
) -> tuple[ObserverGains, Certificate]:
    """Minimise the certified bound on |e_3| subject to the pole region and noise limit.

    Scaled problem (module docstring): variables P = P^T (3x3), Y = P L~ (3x1); for each
    vertex r_v, the attractive-ellipsoid LMI ::

        [[A~^T P + P A~ - C^T Y^T - Y C + alpha P, r_v P e_3], [r_v e_3^T P, -alpha]] <= 0,

    alpha-stability  A_cl^T P + P A_cl + 2 sigma~ P <= 0, the disk |lambda| <= rho~
    [[-rho~ P, P A_cl], [A_cl^T P, -rho~ P]] <= 0, the bounded-real lemma for the noise
    channel, P >= eps I, and [[gamma, e_3^T], [e_3, P]] >= 0 (gamma >= (P^-1)_33);
    alpha is a cvxpy Parameter (the problem compiles once) chosen by :func:`line_search`.
    """
    w = spec.bandwidth
    S = spec.scale
    P = cp.Variable((3, 3), symmetric=True)
    Y = cp.Variable((3, 1))
    gamma = cp.Variable()
    alpha = cp.Parameter(nonneg=True)
    sig, rho = spec.decay / w, spec.radius / w
    PAcl = P @ CHAIN - Y @ C1
    M = PAcl + PAcl.T
    cons = [P >> eps * np.eye(3), cp.bmat([[cp.reshape(gamma, (1, 1), order="F"), E3.T], [E3, P]]) >> 0]
    cons.append(M + 2 * sig * P << 0)
    cons.append(_sym(cp.bmat([[-rho * P, PAcl], [PAcl.T, -rho * P]])) << 0)
    v_s = spec.noise_bound / S[0]  # noise amplitude in scaled units
    mu = cp.Variable(2, nonneg=True)
    cons.append(mu[0] + mu[1] <= alpha)
    for r in sorted(set(spec.r_range)):
        cons.append(_ellipsoid_lmi(M, P, Y, r, alpha, mu, v_s) << 0)
    if spec.noise_hinf is not None:
        # noise v on x_1 enters e~ through L~ / S_1-scaled units; output e~_3 S_3 -> xhat_3
        g_noise = spec.noise_hinf * S[0] / S[2]
        Cz = E3.T
        cons.append(
            _sym(
                cp.bmat(
                    [
                        [M, Y, Cz.T],
                        [Y.T, -(g_noise**2) * np.ones((1, 1)), np.zeros((1, 1))],
                        [Cz, np.zeros((1, 1)), -np.ones((1, 1))],
                    ]
                )
            )
            << 0
        )
    prob = cp.Problem(cp.Minimize(gamma), cons)
    results, statuses = _sweep(prob, alpha, gamma, P, Y, solver, alphas, (1e-3, 2 * rho, _identity))
    best = results[0] if results else None
    if best is None and solver is Solver.CLARABEL and _errored(statuses):
        return synthesize_continuous(spec, Solver.SCS, alphas, eps)
    if best is None:
        raise SynthesisError(_diagnose(spec, statuses))
    _, _, Pv, Yv, _ = best
    assert Yv is not None  # the synthesis sweeps record Y
    L_scaled = np.linalg.solve(Pv, Yv).ravel()
    L = L_scaled * w * S / S[0]  # unscale: L_i = L~_i w S_i / S_1
    gains = ObserverGains(L, "continuous")
    # Clarabel first (it falls back to SCS itself): with the gains given the analysis is a
    # smaller problem, which Clarabel solved on the default preset where it failed the synthesis
    cert = analyze_continuous(spec, gains)
    return gains, cert


def analyze_continuous(
    spec: ChannelSpec, gains: ObserverGains, solver: Solver = Solver.CLARABEL, alphas: np.ndarray | None = None
) -> Certificate:
    """The tightest attractive ellipsoid for *given* gains (P only), per-component bounds.

    ``alphas``: decay rates to try [1/s] (default: 40 from 1e-3 to 1.99 times the slowest
    error pole's rate, below the boundary alpha < 2 min(-Re eig) of the LMI)."""
    w = spec.bandwidth
    S = spec.scale
    Lt = (gains.L * S[0] / (w * S)).reshape(3, 1)
    Acl = CHAIN - Lt @ C1
    rate = float(np.min(-np.real(np.linalg.eigvals(Acl))))
    if not rate > 0:
        raise SynthesisError(
            f"gains {gains.L.tolist()}: error dynamics not stable (eigenvalues {np.linalg.eigvals(Acl)})"
        )
    P = cp.Variable((3, 3), symmetric=True)
    gamma = cp.Variable()
    alpha = cp.Parameter(nonneg=True)
    M = P @ Acl + Acl.T @ P
    cons = [P >> 1e-9 * np.eye(3), cp.bmat([[cp.reshape(gamma, (1, 1), order="F"), E3.T], [E3, P]]) >> 0]
    v_s = spec.noise_bound / S[0]
    mu = cp.Variable(2, nonneg=True)
    cons.append(mu[0] + mu[1] <= alpha)
    for r in sorted(set(spec.r_range)):
        cons.append(_ellipsoid_lmi(M, P, P @ Lt, r, alpha, mu, v_s) << 0)
    prob = cp.Problem(cp.Minimize(gamma), cons)
    points = None if alphas is None else np.asarray(alphas) / w
    results, _ = _sweep(prob, alpha, gamma, P, None, solver, points, (1e-3 * rate, 1.99 * rate, _identity))
    # unscale: e = S e~, e~^T Pt e~ <= 1  <=>  e^T (S^-1 Pt S^-1) e <= 1; alpha~ = alpha / w
    Sinv = np.diag(1.0 / S)
    solutions = [(a, Sinv @ Pt @ Sinv, st) for _, a, Pt, _, st in results]
    # the best solution whose P is positive definite in floating point
    solutions = [x for x in solutions if np.all(np.diag(np.linalg.inv(x[1])) > 0)]
    if not solutions and solver is Solver.CLARABEL:
        return analyze_continuous(spec, gains, Solver.SCS, alphas)
    if not solutions:
        raise SynthesisError("analysis LMI infeasible for every decay rate tried")
    a_best, P_unscaled, status = solutions[0]
    bounds = np.sqrt(np.diag(np.linalg.inv(P_unscaled)))
    return Certificate(
        P_unscaled, a_best * w, float(bounds[2]), bounds, tuple(sorted(set(spec.r_range))), solver.value, status
    )


def _ellipsoid_lmi(
    M: cp.Expression, P: cp.Expression, PL: cp.Expression, r: float, alpha: cp.Parameter, mu: cp.Variable, v_s: float
) -> cp.Expression:
    """S-procedure for V = e^T P e with |G~| <= 1 and |v~| <= v_s (scaled units):
    dV/dt + alpha V - mu_1 G~^2 - mu_2 v~^2 / v_s^2 <= 0 and mu_1 + mu_2 <= alpha make
    {V <= 1} invariant and attractive. Without noise the v-row is dropped (mu_2 = 0)."""
    if v_s == 0:
        return _sym(cp.bmat([[M + alpha * P, r * P @ E3], [r * E3.T @ P, -cp.reshape(mu[0], (1, 1), order="F")]]))
    z = np.zeros((1, 1))
    return _sym(
        cp.bmat(
            [
                [M + alpha * P, r * P @ E3, PL],
                [r * E3.T @ P, -cp.reshape(mu[0], (1, 1), order="F"), z],
                [PL.T, z, -cp.reshape(mu[1], (1, 1), order="F") / v_s**2],
            ]
        )
    )


def _diagnose(spec: ChannelSpec, statuses: list[str]) -> str:
    """Which constraint makes the synthesis infeasible (drop each in turn)."""
    parts = [f"observer synthesis infeasible (solver said {sorted(set(statuses))})"]
    if spec.noise_hinf is not None:
        relaxed = ChannelSpec(
            spec.g3_hat, spec.r_range, spec.G_bar, spec.bandwidth, spec.decay, spec.radius, spec.noise_bound, None
        )
        try:
            synthesize_continuous(relaxed)
            parts.append(
                f"the noise limit noise_hinf = {spec.noise_hinf:g} binds: without it the problem is feasible; "
                f"Gao's ESO at w0 = decay {spec.decay:g} 1/s would have noise gain "
                f"{gao_noise_gains(spec.decay, spec.g3_hat)[0]:.4g}"
            )
        except SynthesisError:
            parts.append("it stays infeasible without the noise limit: the pole region (decay, radius) binds")
    else:
        parts.append(f"the pole region binds: decay {spec.decay:g} 1/s within radius {spec.radius:g} rad/s")
    return "; ".join(parts)


def disturbance_box(spec: ChannelSpec, Ts: float) -> np.ndarray:
    """Per-step disturbance bound (unscaled) of the discrete error: w = int_0^Ts
    exp(A (Ts - s)) E r G(s) ds lies in the box |w_i| <= r_max G_bar (g3 Ts^3/6, g3 Ts^2/2, Ts)."""
    g, G, r = spec.g3_hat, spec.G_bar, spec.r_range[1]
    return r * G * np.array([g * Ts**3 / 6, g * Ts**2 / 2, Ts])


def synthesize_discrete(
    spec: ChannelSpec,
    Ts: float,
    disk_radius: float = DesignSpec.disk_radius,
    solver: Solver = Solver.CLARABEL,
    lambdas: np.ndarray | None = None,
) -> tuple[ObserverGains, Certificate]:
    """The best of :func:`discrete_candidates` (smallest bound on |e_3|)."""
    return discrete_candidates(spec, Ts, disk_radius, solver, lambdas)[0]


def discrete_candidates(
    spec: ChannelSpec,
    Ts: float,
    disk_radius: float = DesignSpec.disk_radius,
    solver: Solver = Solver.CLARABEL,
    lambdas: np.ndarray | None = None,
) -> list[tuple[ObserverGains, Certificate]]:
    """Predictor-form observer xhat+ = Phi xhat + Gamma u + L (y - C xhat) at sample time Ts.

    Error e+ = (Phi - L C) e + w + L v with w in :func:`disturbance_box` and |v| <=
    noise_bound. Scaled (as in the continuous case, T~ = w Ts) with P, Y = P L~:
    for every vertex w_j of the box and v = +-v_s, the S-procedure LMI ::

        [[lambda P, 0, A_cl^T P], [0, 1 - lambda, (P w_j + Y v)^T], [P A_cl, P w_j + Y v, P]] >= 0,

    the disk |eig| <= disk_radius, and min gamma >= (P^-1)_33; lambda by line search.
    """
    if not 0 < disk_radius < 1:
        raise ValueError(f"disk_radius = {disk_radius!r}: must be in (0, 1)")
    if not Ts > 0:
        raise ValueError(f"Ts = {Ts!r}: must be > 0 s")
    w = spec.bandwidth
    S = spec.scale
    Phi = discretize(CHAIN, w * Ts)
    P = cp.Variable((3, 3), symmetric=True)
    Y = cp.Variable((3, 1))
    gamma = cp.Variable()
    lam = cp.Parameter(nonneg=True)
    PAcl = P @ Phi - Y @ C1
    disk = _sym(cp.bmat([[-disk_radius * P, PAcl], [PAcl.T, -disk_radius * P]])) << 0
    prob = cp.Problem(cp.Minimize(gamma), _discrete_ellipsoid(spec, Ts, P, PAcl, Y, gamma, lam, [disk]))
    # lambda close to 1 matters (slow decay per step): search 1 - lambda on a log scale
    results, statuses = _sweep(prob, lam, gamma, P, Y, solver, lambdas, (1e-3, 0.98, lambda x: 1.0 - x))
    if not results and solver is Solver.CLARABEL and _errored(statuses):
        return discrete_candidates(spec, Ts, disk_radius, Solver.SCS, lambdas)
    if not results:
        raise SynthesisError(
            f"discrete observer synthesis infeasible at Ts = {Ts:g} s (solver said {sorted(set(statuses))}); "
            f"the disk |z| <= {disk_radius:g} or the sample time binds"
        )
    out = []
    for _, l_k, Pt, Yt, status in results:
        assert Yt is not None
        cert = _discrete_certificate(spec, l_k, Pt, solver, status)
        if cert is not None:
            out.append((ObserverGains(S * np.linalg.solve(Pt, Yt).ravel() / S[0], "discrete", Ts), cert))
    if not out:
        raise SynthesisError(f"discrete observer synthesis at Ts = {Ts:g} s: no solution with a positive definite P")
    return out


def analyze_discrete(
    spec: ChannelSpec, gains: ObserverGains, solver: Solver = Solver.CLARABEL, lambdas: np.ndarray | None = None
) -> Certificate:
    """The tightest invariant ellipsoid for *given* discrete gains (P only): the
    S-procedure LMIs of :func:`discrete_candidates` with L fixed, without the disk (the
    poles are those of the gains; the re-check reads them). Linear in P and gamma at each
    lambda, smaller and better conditioned than the synthesis: the repair of a synthesis
    point a hair outside its LMI, as :func:`analyze_continuous` is in continuous time.

    ``lambdas``: contraction factors to try (default: a line search of 1 - lambda, log
    scale, below 1 - rho(A_cl)^2, at most 0.98)."""
    if gains.Ts is None:
        raise ValueError("gains: discrete gains with their sample time Ts needed")
    S = spec.scale
    Lt = (gains.L * S[0] / S).reshape(3, 1)  # the synthesis' P^-1 Y
    Acl = discretize(CHAIN, spec.bandwidth * gains.Ts) - Lt @ C1
    rho = float(np.abs(np.linalg.eigvals(Acl)).max())
    if not rho < 1:
        raise SynthesisError(f"gains {gains.L.tolist()}: discrete error dynamics not stable")
    P = cp.Variable((3, 3), symmetric=True)
    gamma = cp.Variable()
    lam = cp.Parameter(nonneg=True)
    prob = cp.Problem(cp.Minimize(gamma), _discrete_ellipsoid(spec, gains.Ts, P, P @ Acl, P @ Lt, gamma, lam))
    # lambda >= rho(Acl)^2 is necessary (the (1, 3) block): search 1 - lambda below it
    hi = min(0.98, 1.0 - rho**2)
    results, _ = _sweep(prob, lam, gamma, P, None, solver, lambdas, (min(1e-3, hi / 2), hi, lambda x: 1.0 - x))
    for _, l_k, Pt, _, status in results:
        cert = _discrete_certificate(spec, l_k, Pt, solver, status)
        if cert is not None:
            return cert
    raise SynthesisError("discrete analysis LMI infeasible for every contraction factor tried")


def _discrete_ellipsoid(
    spec: ChannelSpec,
    Ts: float,
    P: cp.Variable,
    PAcl: cp.Expression,
    PL: cp.Expression,
    gamma: cp.Variable,
    lam: cp.Parameter,
    between: list[cp.Constraint] | None = None,
) -> list[cp.Constraint]:
    """The discrete certificate's constraints in scaled units (:func:`discrete_candidates`):
    P > 0, gamma >= (P^-1)_33, then ``between`` (the synthesis' disk: the order the solver
    sees is kept), then the S-procedure LMI at every vertex of the disturbance box and the
    noise, with ``PAcl`` = P A_cl and ``PL`` = P L~ (Y in the synthesis)."""
    S = spec.scale
    box = disturbance_box(spec, Ts) / S
    v_s = spec.noise_bound / S[0]
    cons = [P >> 1e-9 * np.eye(3), cp.bmat([[cp.reshape(gamma, (1, 1), order="F"), E3.T], [E3, P]]) >> 0]
    cons += between or []
    z31, z13 = np.zeros((3, 1)), np.zeros((1, 3))
    for s2 in (1, -1):
        for s3 in (1, -1):
            wj = (box * np.array([1, s2, s3])).reshape(3, 1)
            for sv in (1, -1) if v_s > 0 else (0,):
                col = P @ wj + sv * v_s * PL
                lmi = cp.bmat(
                    [[lam * P, z31, PAcl.T], [z13, cp.reshape(1 - lam, (1, 1), order="F"), col.T], [PAcl, col, P]]
                )
                cons.append(_sym(lmi) >> 0)
    return cons


def _discrete_certificate(
    spec: ChannelSpec, lam: float, Pt: np.ndarray, solver: Solver, status: str
) -> Certificate | None:
    """The certificate of a scaled solution ``Pt`` (unscaled: e = S e~), None when P is not
    positive definite in floating point (no certificate)."""
    Sinv = np.diag(1.0 / spec.scale)
    P_un = Sinv @ Pt @ Sinv
    d = np.diag(np.linalg.inv(P_un))
    if not np.all(d > 0):
        return None
    bounds = np.sqrt(d)
    return Certificate(P_un, lam, float(bounds[2]), bounds, tuple(sorted(set(spec.r_range))), solver.value, status)


def decay_lmi_feasible(Acl: np.ndarray, alpha: float, solver: Solver = Solver.CLARABEL) -> bool:
    """Is there P >= I with Acl^T P + P Acl + alpha P <= -I? (alpha-stability LMI; its
    feasibility boundary is alpha = 2 min(-Re eig(Acl)), Chilali & Gahinet 1996)."""
    n = Acl.shape[0]
    P = cp.Variable((n, n), symmetric=True)
    prob = cp.Problem(cp.Minimize(0), [P >> np.eye(n), _sym(Acl.T @ P + P @ Acl + alpha * P) << -np.eye(n)])
    return _solve(prob, solver) == "optimal"


def lmi_decay_rate(Acl: np.ndarray, rtol: float = 1e-4, solver: Solver = Solver.CLARABEL) -> float:
    """Largest alpha for which :func:`decay_lmi_feasible` holds, by bisection."""
    lo, hi = 0.0, 1.0
    while decay_lmi_feasible(Acl, hi, solver):
        lo, hi = hi, 2 * hi
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if decay_lmi_feasible(Acl, mid, solver) else (lo, mid)
    return 0.5 * (lo + hi)
