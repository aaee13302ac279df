"""Configuration schema, loading and validation.

A configuration is a TOML file parsed into frozen dataclasses. Every number is SI
(kg, m, s, N, rad) unless its name says otherwise. A preset shipped with the package
(``aerobat/presets/*.toml``) is the base; a user file given with ``--config`` overrides
any of its fields (tables are merged key by key, arrays of tables such as ``bands`` and
``thrusters`` are replaced whole). The file may name its base preset with a top-level
``preset = "NAME"`` key.

Validation happens before any derivation and reports *every* problem at once, each
naming the field path, the offending value and what would be valid, e.g.
``guard.mass = -0.07: must be > 0 kg``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from aerobat.errors import ConfigError
from aerobat.schema import (
    Mat3,
    NonEmpty,
    NonZero,
    OneOf,
    Range,
    SpdInertia,
    Vec3,
    cross_rule,
    documented,
    parse_toml,
    read,
    read_toml,
)

# --- field rules (aerobat.schema) ------------------------------------------------------
POSITIVE = Range(0, lo_open=True)
NONNEGATIVE = Range(0)
HARMONICS = Range(1, 64)
STRIPS = Range(1, 32)
AERO_MODELS = ("unsteady", "separated", "quasi_steady", "none")
#: the separated-flow model's span coupling (docs/aerodynamics.md, "Span coupling at high incidence")
SPAN_COUPLINGS = ("fading", "planar")

_f = documented  # the short name this module's schema uses


@dataclass(frozen=True)
class EnvironmentConfig:
    """Gravity and air."""

    gravity: float = _f("gravitational acceleration, along world -z", "m/s^2", POSITIVE)
    air_density: float = _f("air density (used by the aerodynamics)", "kg/m^3", POSITIVE)


@dataclass(frozen=True)
class RigidBodyConfig:
    """Mass properties of one rigid body, in its own frame."""

    mass: float = _f("mass", "kg", POSITIVE)
    com: Vec3 = _f("centre of mass in the body's frame", "m")
    inertia: Mat3 = _f(
        "inertia tensor about the centre of mass, in the body's frame (3 numbers: the diagonal; or a 3x3 table)",
        "kg m^2",
        SpdInertia(),
    )


@dataclass(frozen=True)
class BodyConfig(RigidBodyConfig):
    """Aerobat's core body (fuselage, battery, electronics, kinetic sculpture)."""

    mount_rpy: Vec3 = _f(
        "nominal attitude of Aerobat in the guard, as ZYX Euler angles (roll, pitch, yaw) "
        "of the mount frame in the guard frame; the body's Euler coordinates are relative "
        "to this mount frame",
        "rad",
        default=(0.0, 0.0, 0.0),
    )
    mount_position: Vec3 = _f(
        "origin of the mount frame in the guard frame; p_A is measured from here",
        "m",
        default=(0.0, 0.0, 0.0),
    )


@dataclass(frozen=True)
class WingSegmentConfig(RigidBodyConfig):
    """One wing segment of the left wing (the right wing is its mirror image in the
    body's x-z plane). Segment frame: origin at the joint, x along the joint axis
    (the body's roll axis), y along the span (outboard)."""

    span: float = _f("spanwise length of the segment", "m", POSITIVE, default=0.1)
    chord_root: float = _f("chord at the inboard end", "m", NONNEGATIVE, default=0.05)
    chord_tip: float = _f("chord at the outboard end", "m", NONNEGATIVE, default=0.05)


@dataclass(frozen=True)
class WingConfig:
    """Both wings (mirror-symmetric), each a proximal (armwing) and distal (handwing)
    segment. The proximal segment turns by the flap angle about the body's roll axis at
    the shoulder; the distal segment folds by the fold angle about the same axis at the
    elbow (the outboard end of the proximal segment)."""

    proximal: WingSegmentConfig = _f("proximal segment")
    distal: WingSegmentConfig = _f("distal segment")
    shoulder: Vec3 = _f("left shoulder joint in the body frame (y >= 0)", "m")


@dataclass(frozen=True)
class BandConfig:
    """One rubber band between an anchor on the guard and an anchor on Aerobat's body,
    potential 1/2 k (|d| - l0)^2 (a bilateral spring: it also pushes when |d| < l0)."""

    guard_anchor: Vec3 = _f("anchor on the guard, guard frame", "m")
    body_anchor: Vec3 = _f("anchor on Aerobat's body, body frame", "m")
    stiffness: float = _f("axial stiffness k", "N/m", NONNEGATIVE)
    rest_length: float = _f("rest length l0", "m", NONNEGATIVE)
    damping: float = _f("axial damping (Rayleigh)", "N s/m", NONNEGATIVE, default=0.0)
    lateral_damping: float = _f(
        "damping of the anchors' relative velocity across the band (Rayleigh; docs/model.md, 'Band damping')",
        "N s/m",
        NONNEGATIVE,
        default=0.0,
    )


@dataclass(frozen=True)
class ThrusterConfig:
    """One guard thruster. Body wrench per newton: [d; r x d + kappa d]."""

    name: str = _f("label")
    position: Vec3 = _f("thrust point r in the guard frame", "m")
    direction: Vec3 = _f("thrust direction d in the guard frame (normalised on load)", "", NonZero())
    reaction_torque_coefficient: float = _f("reaction torque per newton about d (sign = spin direction)", "m")
    f_min: float = _f("lower thrust limit", "N")
    f_max: float = _f("upper thrust limit", "N")


@dataclass(frozen=True)
class GaitConfig:
    """The prescribed wing-joint trajectory a(t), a truncated Fourier series fitted to
    the packaged gait cycle (aerobat/data/aerobat_gait_joint_angles.csv)."""

    frequency: float = _f("flapping frequency", "Hz", POSITIVE)
    harmonics: int = _f("number of Fourier harmonics in the fit", "", HARMONICS)


@dataclass(frozen=True)
class AeroConfig:
    """Aerodynamics of the wings (docs/design.md, "Aerodynamics"; docs/aerodynamics.md)."""

    model: str = _f(
        "'unsteady' (lifting line + Wagner lag states), 'separated' (the same with the leading-edge "
        "suction lost and a normal leading-edge-vortex force, valid to 90 deg; docs/aerodynamics.md), "
        "'quasi_steady' (Dickinson et al. 1999 blade elements) or 'none'",
        "",
        OneOf(*AERO_MODELS),
        default="unsteady",
    )
    strips_proximal: int = _f("blade elements per proximal segment (each wing)", "", STRIPS, default=3)
    strips_distal: int = _f("blade elements per distal segment (each wing)", "", STRIPS, default=5)
    wagner_psi1: float = _f("Wagner psi_1 (R. T. Jones)", "", NONNEGATIVE, default=0.165)
    wagner_eps1: float = _f("Wagner eps_1 (R. T. Jones)", "", POSITIVE, default=0.0455)
    wagner_psi2: float = _f("Wagner psi_2 (R. T. Jones)", "", NONNEGATIVE, default=0.335)
    wagner_eps2: float = _f("Wagner eps_2 (R. T. Jones)", "", POSITIVE, default=0.3)
    wind: Vec3 = _f("uniform wind velocity, world frame", "m/s", default=(0.0, 0.0, 0.0))
    span_coupling: str = _f(
        "the 'separated' model's coupling of the strips through the lifting line's downwash: 'fading' "
        "(follows the attached share of the flow, the dynamic-pressure-weighted cos^2 of the incidence, "
        "with the planar wing's broadside loading on the strips at 90 deg) or 'planar' (Prandtl's straight "
        "line at every incidence, which cancels the wings' damping of body roll; docs/aerodynamics.md, "
        "'Span coupling at high incidence'); 'unsteady' is the paper's attached-flow line, always planar",
        "",
        OneOf(*SPAN_COUPLINGS),
        default="fading",
    )
    added_mass: bool = _f(
        "add each strip's apparent mass to the kinetic energy, so that D(q) and H(q, dq) carry it: "
        "rho pi c^2 b / 4 in translation normal to the strip and rho pi c^4 b / 128 in pitch about "
        "mid-chord, the flat plate's in potential flow (Theodorsen 1935, NACA Report 496; "
        "Bisplinghoff, Ashley & Halfman, Aeroelasticity, 1955; docs/model.md, 'Added mass')",
        default=False,
    )


@dataclass(frozen=True)
class Config:
    """A whole aerobat configuration (one preset, possibly overridden)."""

    name: str = _f("configuration name")
    description: str = _f("one-line description")
    environment: EnvironmentConfig = _f("gravity and air")
    guard: RigidBodyConfig = _f("the guard (frame, motors, electronics)")
    body: BodyConfig = _f("Aerobat's core body")
    wing: WingConfig = _f("the wings")
    bands: tuple[BandConfig, ...] = _f("rubber bands (array of tables)", "", NonEmpty())
    thrusters: tuple[ThrusterConfig, ...] = _f("guard thrusters (array of tables)", "", NonEmpty())
    gait: GaitConfig = _f("prescribed wing gait")
    aero: AeroConfig = _f("wing aerodynamics", default_factory=AeroConfig)

    @property
    def total_mass(self) -> float:
        """Mass of guard + Aerobat (body and four wing segments). [kg]"""
        w = self.wing
        return self.guard.mass + self.body.mass + 2.0 * (w.proximal.mass + w.distal.mass)

    @property
    def aerobat_mass(self) -> float:
        """Mass of Aerobat alone (body and four wing segments). [kg]"""
        return self.total_mass - self.guard.mass

    def with_aero(self, **changes: Any) -> Config:
        """This configuration with fields of its ``[aero]`` table changed (e.g.
        ``model="separated", added_mass=True``)."""
        return dataclasses.replace(self, aero=dataclasses.replace(self.aero, **changes))

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict of the resolved configuration (JSON-serialisable)."""
        return json.loads(json.dumps(dataclasses.asdict(self)))

    def digest(self) -> str:
        """SHA-256 of the canonical JSON of the resolved configuration, without the fields
        of :data:`DIGEST_OMITTED` where they leave the model as it was: options added later
        that leave the model as it was keep the hashes of the files made before them."""
        d = self.to_dict()
        for table, key, leaves_model in DIGEST_OMITTED:
            if leaves_model(d[table]):
                del d[table][key]
        text = json.dumps(d, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()


#: (table, key, leaves_model) of the fields that :meth:`Config.digest` leaves out where
#: ``leaves_model(table)`` says they leave the model as it was before the field existed:
#: ``aero.added_mass`` off; ``aero.span_coupling`` with another model than ``separated``
#: (which it does not shape) or ``"planar"`` (the separated model as it was)
DIGEST_OMITTED: tuple[tuple[str, str, Callable[[dict[str, Any]], bool]], ...] = (
    ("aero", "added_mass", lambda t: t["added_mass"] is False),
    ("aero", "span_coupling", lambda t: t["model"] != "separated" or t["span_coupling"] == "planar"),
)


# --- rules over several fields (aerobat.schema.cross_rule; listed in the reference) -----


@cross_rule(ThrusterConfig, at="f_min", needs=("f_min", "f_max"), text="<= f_max of the same thruster")
def _thrust_limits(v: Mapping[str, Any]) -> Iterator[tuple[str, Any, str]]:
    if not v["f_min"] <= v["f_max"]:
        yield "f_min", v["f_min"], f"must be <= f_max = {v['f_max']!r} N"


@cross_rule(
    AeroConfig,
    at="wagner_psi1",
    needs=("wagner_psi1", "wagner_psi2"),
    text="wagner_psi1 + wagner_psi2 < 1 (Phi(0) = 1 - psi_1 - psi_2 > 0)",
)
def _wagner_at_zero(v: Mapping[str, Any]) -> Iterator[tuple[str, Any, str]]:
    total = v["wagner_psi1"] + v["wagner_psi2"]
    if not total < 1:
        yield "wagner_psi1 + wagner_psi2", total, "must be < 1 (Phi(0) = 1 - psi_1 - psi_2 > 0)"


@cross_rule(
    WingConfig, at="shoulder", needs=("shoulder",), text="y >= 0 (the left shoulder; the right one is its mirror image)"
)
def _left_shoulder(v: Mapping[str, Any]) -> Iterator[tuple[str, Any, str]]:
    if not v["shoulder"][1] >= 0:
        yield "shoulder", v["shoulder"], "y must be >= 0 m (it is the left shoulder; the right one is its mirror image)"


@cross_rule(Config, at="thrusters[].name", needs=("thrusters",), text="unique among the thrusters")
def _unique_thruster_names(v: Mapping[str, Any]) -> Iterator[tuple[str, Any, str]]:
    names = [t.name for t in v["thrusters"]]
    for i, name in enumerate(names):
        if names.count(name) > 1:
            yield f"thrusters[{i}].name", name, "duplicate thruster name (the names must be unique)"


# --- loading -------------------------------------------------------------------------


def preset_names() -> list[str]:
    """Names of the presets shipped with the package."""
    folder = resources.files("aerobat") / "presets"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def preset_text(name: str) -> str:
    """The TOML text of a shipped preset (with its source comments)."""
    if name not in preset_names():
        raise ConfigError([f"preset = {name!r}: unknown; valid presets: {', '.join(preset_names())}"])
    return (resources.files("aerobat") / "presets" / f"{name}.toml").read_text()


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = dict(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], value)
        else:
            out[key] = value
    return out


def load_config(preset: str | None = None, config_file: str | Path | None = None) -> Config:
    """Load a preset, optionally overridden by a user TOML file, and validate it.

    Parameters
    ----------
    preset : name of a shipped preset; default: the file's ``preset`` key, else ``"paper"``.
    config_file : path of a TOML file whose fields override the preset.

    Raises
    ------
    ConfigError
        listing every invalid field (path, value, what is valid).
    """
    user = read_toml(config_file, "--config") if config_file is not None else {}
    base_name = preset or user.pop("preset", None) or "paper"
    user.pop("preset", None)
    if not isinstance(base_name, str):
        raise ConfigError([f"preset = {base_name!r}: must be a preset name ({', '.join(preset_names())})"])
    raw = _merge(parse_toml(preset_text(base_name), f"preset {base_name!r}"), user)
    return config_from_dict(raw)


def config_from_dict(raw: dict[str, Any]) -> Config:
    """Build and validate a :class:`Config` from a nested dict (as parsed from TOML)."""
    return read(Config, raw)
