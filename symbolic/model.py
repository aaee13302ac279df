"""The Model: named CasADi Functions of the 14-DoF system, derived from a Config.

:func:`derive` builds it; :func:`save_model` / :func:`load_model` write and read the
``model/`` folder (``*.casadi`` files loadable by ``casadi.Function.load`` plus
``model.json``), the contract later stages rely on.

Equations (docs/design.md, "The model"; the paper's Eq. 4 corrected: ddot a instead of
dot a, and +J^T y): D(q) ddq + H(q, dq) = B(q) u + Q_damping(q, dq) + Q_ext, with the partition
f = guard ∪ body (12 free coordinates) and a = wings (prescribed):

    D_ff ddq_f = -D_fa dda - H_f + B_f u + Q_damping,f + Q_ext,f.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from aerobat import __version__
from aerobat.config import Config, config_from_dict
from aerobat.errors import ArtefactError
from aerobat.io import atomic_folder, read_json_artefact, write_json
from aerobat.symbolic import coordinates as co
from aerobat.symbolic import state as plant_state
from aerobat.symbolic.aero.added_mass import added_mass_bodies
from aerobat.symbolic.aero.diagnostics import domain_report
from aerobat.symbolic.aero.strips import strip_layout
from aerobat.symbolic.bands import band_potential, band_rayleigh
from aerobat.symbolic.gait import Gait, fit_gait
from aerobat.symbolic.kinematics import KinematicTree, build_tree, forward_kinematics, named_points, point_world
from aerobat.symbolic.lagrange import christoffel_coriolis, kinetic_energy, potential_energy
from aerobat.symbolic.linalg import cholesky_solve
from aerobat.symbolic.plant import aero_function, plant_functions
from aerobat.symbolic.recursive import crba, rnea
from aerobat.symbolic.spatial import vee
from aerobat.symbolic.thrusters import Allocation, allocation, thrust_map, wrench_matrix

MODEL_JSON = "model.json"
SCHEMA_VERSION = 1

# name: (docstring) — the saved catalogue; inputs/outputs are named on the Functions.
CATALOGUE: dict[str, str] = {
    "mass_matrix": "D(q), 14x14 symmetric positive definite [kg, kg m, kg m^2]",
    "bias_forces": "H(q, dq) = C(q, dq) dq + G(q), 14 [N, N m]",
    "gravity_forces": "G(q) = dV/dq (gravity and bands), 14 [N, N m]",
    "damping_forces": "Q_damping(q, dq) = -dR/ddq (band Rayleigh damping), 14 [N, N m]",
    "kinetic_energy": "T(q, dq) [J]",
    "potential_energy": "V(q) = gravity + bands [J]",
    "thrust_map": "B(q), 14 x n_thrusters: generalized force per newton of thrust",
    "free_dynamics": "ddq_f (12) of the free coordinates with prescribed wing accelerations dda",
    "free_dynamics_ext": "free_dynamics with external generalized forces Q (14) added",
    "forward_dynamics": "ddq (14) of D ddq + H = tau + Q_damping with every coordinate free",
    "D_g": "guard block D_gg (6x6)",
    "D_gu": "guard-body block D_gu (6x6)",
    "D_ga": "guard-wings block D_ga (6x2)",
    "D_u": "body block D_u (6x6), the paper's D_u",
    "D_ua": "body-wings block D_ua (6x2), the paper's D_ua",
    "H_g": "guard rows of H (6)",
    "H_u": "body rows of H (6), the paper's H_u",
    "gait": "prescribed wing trajectory a(t), da(t), dda(t) (2 each) [rad, rad/s, rad/s^2]",
    "body_poses": "world poses (R_world_<body>, p_world_<body>) of the six rigid bodies",
    "points": "world positions of the named points (band anchors, thrusters, wing points) [m]",
    "body_velocities": "angular velocity (body frame) and origin velocity (world) of the six bodies",
    "aero": "strip aerodynamics aero(q,dq,xi) -> dxi, Q_aero, F_body, M_body, Gamma, downwash",
    "plant": "plant(x,u,t) -> dx, x = [q_f; dq_f; xi] with the gait prescribed (model.json: plant_state)",
    "aero_forces": "aero_forces(x,t) -> Q, generalized aerodynamic forces (14) on the plant state",
}


@dataclass(frozen=True)
class Model:
    """The derived model: configuration, gait, thruster allocation and named Functions.

    Functions (see :data:`CATALOGUE`): ``mass_matrix(q)->D``, ``bias_forces(q,dq)->H``,
    ``kinetic_energy(q,dq)->T``, ``potential_energy(q)->V``, ``thrust_map(q)->B``,
    ``free_dynamics(q,dq,u,dda)->ddq_free`` and the partition blocks.
    """

    config: Config
    gait: Gait
    allocation: Allocation
    functions: dict[str, ca.Function]
    derive_seconds: float = field(default=float("nan"), compare=False)

    def __getitem__(self, name: str) -> ca.Function:
        try:
            return self.functions[name]
        except KeyError:
            raise KeyError(f"no function {name!r}; the model has {', '.join(self.functions)}") from None

    @property
    def mass_matrix(self) -> ca.Function:
        return self.functions["mass_matrix"]

    @property
    def bias_forces(self) -> ca.Function:
        return self.functions["bias_forces"]

    @property
    def thrust_map(self) -> ca.Function:
        return self.functions["thrust_map"]

    @property
    def free_dynamics(self) -> ca.Function:
        return self.functions["free_dynamics"]

    @property
    def n_thrusters(self) -> int:
        return len(self.config.thrusters)

    @property
    def tree(self) -> KinematicTree:
        """The kinematic tree (rebuilt from the configuration)."""
        return build_tree(self.config)

    def coriolis_matrix(self) -> ca.Function:
        """C(q, dq) by Christoffel symbols of D, as ``coriolis_matrix(q,dq)->C``."""
        q, dq = ca.SX.sym("q", co.NQ), ca.SX.sym("dq", co.NQ)
        D = self.mass_matrix(q)
        return ca.Function("coriolis_matrix", [q, dq], [christoffel_coriolis(D, q, dq)], ["q", "dq"], ["C"])

    def hover_thrust(self) -> tuple[float, float]:
        """(weight of guard + Aerobat [N], largest upward thrust with the guard level [N])."""
        W = wrench_matrix(self.config)
        fmax = np.array([t.f_max for t in self.config.thrusters])
        fmin = np.array([t.f_min for t in self.config.thrusters])
        up = W[2, :]
        available = float(np.sum(np.where(up > 0, up * fmax, up * fmin)))
        return self.config.total_mass * self.config.environment.gravity, available


def _fn(name: str, inputs: list[tuple[str, Any]], outputs: list[tuple[str, Any]]) -> ca.Function:
    return ca.Function(
        name,
        [v for _, v in inputs],
        [ca.cse(e) if isinstance(e, ca.SX) else e for _, e in outputs],
        [n for n, _ in inputs],
        [n for n, _ in outputs],
    )


def derive(cfg: Config) -> Model:
    """Derive the model of configuration ``cfg`` (see the module docstring).

    Parameters
    ----------
    cfg : Config
        The validated configuration (:func:`aerobat.config.load_config`); its numbers are
        in SI units (lengths [m], masses [kg], stiffnesses [N/m], the gait frequency [Hz]).

    Returns
    -------
    Model
        The CasADi Functions of :data:`CATALOGUE` (inputs q [m, rad], dq [m/s, rad/s],
        thrusts u [N]; outputs in SI units), the fitted gait and the thrust allocation.
    """
    t0 = time.perf_counter()
    tree = build_tree(cfg)
    g = cfg.environment.gravity
    nu = len(cfg.thrusters)
    q, dq = ca.SX.sym("q", co.NQ), ca.SX.sym("dq", co.NQ)
    u, dda, Q, tau = ca.SX.sym("u", nu), ca.SX.sym("dda", 2), ca.SX.sym("Q", co.NQ), ca.SX.sym("tau", co.NQ)
    t = ca.SX.sym("t")
    zero = ca.SX.zeros(co.NQ)

    added = added_mass_bodies(cfg)  # the strips' apparent mass, if [aero] added_mass
    D = crba(tree, q, added)
    G_band = ca.gradient(band_potential(cfg, tree, q), q)
    H = rnea(tree, q, dq, zero, g, added) + G_band
    G = rnea(tree, q, zero, zero, g) + G_band  # the apparent mass has no weight
    damped = any(b.damping or b.lateral_damping for b in cfg.bands)
    Qd = -ca.gradient(band_rayleigh(cfg, tree, q, dq), dq) if damped else zero
    B = thrust_map(cfg, tree, q, dq)

    F, A, Gd, U = co.FREE, co.WINGS, co.GUARD, co.BODY
    rhs = -D[F, A] @ dda - H[F] + B[F, :] @ u + Qd[F]
    ddq_free_ext = cholesky_solve(D[F, F], rhs + Q[F])
    ddq_free = ca.substitute(ddq_free_ext, Q, ca.SX.zeros(co.NQ))  # the same solve, Q = 0
    ddq_all = cholesky_solve(D, tau - H + Qd)

    gait = fit_gait(cfg.gait.harmonics, cfg.gait.frequency)
    a, da, dda_t = gait.symbolic(t)

    poses = forward_kinematics(tree, q)
    pose_out: list[tuple[str, Any]] = []
    for body in tree.bodies:
        pose = poses[tree.link_of(body)]
        pose_out += [(f"R_world_{body}", pose.R), (f"p_world_{body}", pose.p)]
    vel_out: list[tuple[str, Any]] = []
    for body in tree.bodies:
        pose = poses[tree.link_of(body)]
        vel_out += [
            (f"omega_{body}", vee(pose.R.T @ ca.jtimes(pose.R, q, dq))),
            (f"v_world_{body}", ca.jtimes(pose.p, q, dq)),
        ]
    point_out = []
    for pname, (body, r) in named_points(cfg).items():
        point_out.append((f"p_world_{pname}", point_world(poses[tree.link_of(body)], r)))

    f = {
        "mass_matrix": _fn("mass_matrix", [("q", q)], [("D", D)]),
        "bias_forces": _fn("bias_forces", [("q", q), ("dq", dq)], [("H", H)]),
        "gravity_forces": _fn("gravity_forces", [("q", q)], [("G", G)]),
        "damping_forces": _fn("damping_forces", [("q", q), ("dq", dq)], [("Q_damping", Qd)]),
        "kinetic_energy": _fn("kinetic_energy", [("q", q), ("dq", dq)], [("T", kinetic_energy(tree, q, dq, added))]),
        "potential_energy": _fn("potential_energy", [("q", q)], [("V", potential_energy(cfg, tree, q))]),
        "thrust_map": _fn("thrust_map", [("q", q)], [("B", B)]),
        "free_dynamics": _fn("free_dynamics", [("q", q), ("dq", dq), ("u", u), ("dda", dda)], [("ddq_free", ddq_free)]),
        "free_dynamics_ext": _fn(
            "free_dynamics_ext",
            [("q", q), ("dq", dq), ("u", u), ("dda", dda), ("Q", Q)],
            [("ddq_free", ddq_free_ext)],
        ),
        "forward_dynamics": _fn("forward_dynamics", [("q", q), ("dq", dq), ("tau", tau)], [("ddq", ddq_all)]),
        "D_g": _fn("D_g", [("q", q)], [("D_g", D[Gd, Gd])]),
        "D_gu": _fn("D_gu", [("q", q)], [("D_gu", D[Gd, U])]),
        "D_ga": _fn("D_ga", [("q", q)], [("D_ga", D[Gd, A])]),
        "D_u": _fn("D_u", [("q", q)], [("D_u", D[U, U])]),
        "D_ua": _fn("D_ua", [("q", q)], [("D_ua", D[U, A])]),
        "H_g": _fn("H_g", [("q", q), ("dq", dq)], [("H_g", H[Gd])]),
        "H_u": _fn("H_u", [("q", q), ("dq", dq)], [("H_u", H[U])]),
        "gait": _fn("gait", [("t", t)], [("a", a), ("da", da), ("dda", dda_t)]),
        "body_poses": _fn("body_poses", [("q", q)], pose_out),
        "points": _fn("points", [("q", q)], point_out),
        "body_velocities": _fn("body_velocities", [("q", q), ("dq", dq)], vel_out),
    }
    f["aero"] = aero_function(cfg, tree)[0]
    f.update(plant_functions(f["free_dynamics_ext"], f["gait"], f["aero"], nu))
    return Model(cfg, gait, allocation(cfg), f, time.perf_counter() - t0)


# --- saving and loading --------------------------------------------------------------


def model_json(model: Model) -> dict[str, Any]:
    """The content of ``model.json``."""
    cfg = model.config
    weight, available = model.hover_thrust()
    return {
        "schema_version": SCHEMA_VERSION,
        "toolbox_version": __version__,
        "casadi_version": ca.__version__,  # type: ignore[attr-defined]
        "config_hash": cfg.digest(),
        "coordinates": co.table(),
        "index_sets": {"guard": co.GUARD, "body": co.BODY, "wings": co.WINGS, "free": co.FREE},
        "parameters": cfg.to_dict(),
        "total_mass": cfg.total_mass,
        "aerobat_mass": cfg.aerobat_mass,
        "hover": {"weight_N": weight, "max_upward_thrust_N": available},
        "thrusters": [t.name for t in cfg.thrusters],
        "allocation": {
            "rank": model.allocation.rank,
            "singular_values": model.allocation.singular_values.tolist(),
            "description": model.allocation.describe(),
        },
        "gait": {"frequency": model.gait.frequency, "coefficients": model.gait.coefficients.tolist()},
        "aero": {
            "model": cfg.aero.model,
            "added_mass": cfg.aero.added_mass,
            "strips": [
                {"body": s.body, "station": s.station, "width": s.width, "chord": s.chord, "r_ref": list(s.r_ref)}
                for s in strip_layout(cfg)
            ],
        },
        "domain": _domain_entry(model),
        "plant_state": plant_state.table(model.functions["aero"].size_in(2)[0]),
        "functions": {
            name: {
                "file": f"{name}.casadi",
                "doc": CATALOGUE[name],
                "inputs": {fn.name_in(i): list(fn.size_in(i)) for i in range(fn.n_in())},
                "outputs": {fn.name_out(i): list(fn.size_out(i)) for i in range(fn.n_out())},
            }
            for name, fn in model.functions.items()
        },
    }


def _domain_entry(model: Model) -> dict[str, Any]:
    """The gait's incidence against the aerodynamic model's domain (diagnostics.py)."""
    return domain_report(model, warn=False).to_json()


def save_model(model: Model, out_dir: str | Path) -> Path:
    """Write ``out_dir/model/`` atomically: a failure leaves an existing model untouched.

    Parameters
    ----------
    model : Model
        From :func:`derive`.
    out_dir : str or Path
        The build folder; the model goes into its ``model/`` (replaced if it exists).

    Returns
    -------
    Path
        The model folder, ``out_dir/model``: one ``*.casadi`` file per Function and
        ``model.json`` (the configuration, its hash, the gait, the toolbox version).
    """
    target = Path(out_dir) / "model"
    with atomic_folder(target) as tmp:
        for name, fn in model.functions.items():
            fn.save(str(tmp / f"{name}.casadi"))
        write_json(tmp / MODEL_JSON, model_json(model))
    return target


def model_folder(folder: str | Path) -> Path:
    """The model folder: ``folder`` itself, or its ``model/`` (a build folder). It need not
    hold a model: :func:`load_model` says so when it reads it."""
    folder = Path(folder)
    if not (folder / MODEL_JSON).is_file() and (folder / "model" / MODEL_JSON).is_file():
        return folder / "model"
    return folder


def _read_model_json(folder: Path) -> tuple[dict[str, Any], Config]:
    """model.json of a model folder and its configuration, checked against its hash."""
    meta_path = folder / MODEL_JSON
    meta = read_json_artefact(
        meta_path,
        SCHEMA_VERSION,
        missing=f"{folder}: not a model folder (no {MODEL_JSON}); run `aerobat derive` first",
        wrong_schema=f"{meta_path}: schema_version = {{found!r}}, this toolbox reads {SCHEMA_VERSION}",
    )
    cfg = config_from_dict(meta["parameters"])
    if cfg.digest() != meta["config_hash"]:
        raise ArtefactError(f"{meta_path}: config_hash does not match its parameters (edited by hand?)")
    return meta, cfg


def model_config(folder: str | Path) -> Config:
    """The configuration of a saved model folder (its model.json, checked as
    :func:`load_model` checks it), without loading its Functions."""
    return _read_model_json(model_folder(folder))[1]


def load_model(folder: str | Path) -> Model:
    """Load a model folder written by :func:`save_model`.

    Parameters
    ----------
    folder : str or Path
        The build folder containing ``model/``, or the ``model/`` folder itself.

    Returns
    -------
    Model
        The model as :func:`derive` made it (the Functions loaded, not derived again).

    Raises
    ------
    ArtefactError
        No or corrupt ``model.json``, another schema_version, a configuration hash that does not
        match the stored configuration, or a missing Function file.
    """
    folder = model_folder(folder)
    meta, cfg = _read_model_json(folder)
    functions = {}
    for name, info in meta["functions"].items():
        path = folder / info["file"]
        if not path.is_file():
            raise ArtefactError(f"{path}: missing; the model folder is incomplete")
        functions[name] = ca.Function.load(str(path))
    gait = Gait(np.asarray(meta["gait"]["coefficients"], float), float(meta["gait"]["frequency"]))
    return Model(cfg, gait, allocation(cfg), functions)
