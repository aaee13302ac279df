"""bounds.json as a typed, frozen object (:class:`Bounds`), checked when read."""

from __future__ import annotations

import itertools
import re
from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np

from aerobat.design.artefacts.base import JsonArtefact
from aerobat.design.artefacts.fields import Fields
from aerobat.design.artefacts.spec import spec_from_json, spec_to_json
from aerobat.design.artefacts.trim import trim_from_json, trim_to_json
from aerobat.design.bounds import DisturbanceBound, G3Range
from aerobat.design.simplify import GErrors
from aerobat.design.spec import DesignSpec
from aerobat.design.trim import HoverTrim
from aerobat.symbolic import coordinates as co
from aerobat.symbolic.aero.body_damping import AXES, UNITS, BodyDamping

#: the channels of every artefact: the guard's coordinates, in this order
CHANNELS = tuple(co.NAMES[i] for i in co.GUARD)

_SHA256 = re.compile(r"[0-9a-f]{64}")


@dataclass(frozen=True)
class LogRecord:
    """A flight-log file measured bounds came from: its name, format and the SHA-256 of
    its bytes (empty only for a simulated log, format ``"simulation"``, which has no file)."""

    name: str
    format: str
    sha256: str


@dataclass(frozen=True)
class Provenance:
    """Where the bounds come from: ``"model"`` (``aerobat bounds``, the default) or
    ``"measured"`` (``aerobat identify``, from the flight logs in ``logs``)."""

    kind: str = "model"
    logs: tuple[LogRecord, ...] = ()

    @staticmethod
    def measured(logs: tuple[tuple[str, str, str], ...]) -> Provenance:
        """Measured from the logs (name, format, sha256)."""
        return Provenance("measured", tuple(LogRecord(*r) for r in logs))


@dataclass(frozen=True)
class HangStability:
    """Is Aerobat's hang in its bands stable with the guard held? The Floquet analysis of
    :mod:`aerobat.design.floquet`: the largest multipliers (complex, as [re, im], largest
    modulus first), the body coordinate that names the least damped mode, the gait
    frequency [Hz], the periodic orbit's residual |P(s*) - s*| and how it was found."""

    multipliers: tuple[tuple[float, float], ...]
    mode: str
    frequency: float
    orbit_residual: float
    method: str

    @property
    def spectral_radius(self) -> float:
        """max |mu|: the growth per gait cycle of the least damped mode."""
        re, im = self.multipliers[0]
        return float(np.hypot(re, im))

    @property
    def stable(self) -> bool:
        return self.spectral_radius < 1.0

    @property
    def doubling_cycles(self) -> float | None:
        """Gait cycles for the least damped mode to double (None when it decays, inf when neutral)."""
        r = self.spectral_radius
        if r < 1.0:
            return None
        return float(np.log(2.0) / np.log(r)) if r > 1.0 else float("inf")

    def summary(self) -> str:
        """One line: the verdict, the multiplier and its mode."""
        verdict = "stable" if self.stable else "UNSTABLE"
        return (
            f"Aerobat's hang in its bands (guard held): {verdict}, largest Floquet multiplier "
            f"{self.spectral_radius:.4f} per cycle ({self.mode} mode)"
        )

    def report(self) -> str:
        """:meth:`summary` and, when the mode grows, how fast: the line ``aerobat bounds`` prints."""
        line, doubling = self.summary(), self.doubling_cycles
        if doubling is None:  # r < 1
            return line
        return (
            f"{line}: a swing doubles every {doubling:.1f} cycles ({doubling / self.frequency:.2f} s) with the "
            "guard held; the flying guard yields to it, so fly the design to see whether the closed loop holds "
            "it, and where it does not, the design's swing damper damps it (docs/model.md, 'Band damping')"
        )


@dataclass(frozen=True, eq=False)
class Bounds(JsonArtefact):
    """What the observer design starts from (``aerobat bounds``, docs/observer.md).

    channels: the guard coordinates (:data:`CHANNELS`); G: the identified |G| =
    |dx_3/dt| per channel [N/s, N m/s] and how; G_margin: the design's factor on its peak
    (:attr:`design_G_bar`); g3: the ranges of g_3 over the hover envelope; trim: the hover
    trim; allocation_rank: the rank of the thrusters' wrench map (the controller's
    structure follows from it); toolbox_version, config_hash: what made it, from which
    configuration; spec: the design spec the bounds were found with; g_errors: the
    simplified g against the exact one over the hover envelope
    (:class:`~aerobat.design.simplify.GErrors`; None in a file written before it);
    provenance: from the model or measured from flight logs (:class:`Provenance`); hang:
    the stability of Aerobat's hang with the guard held (:class:`HangStability`; None when
    not analysed: a held body, ``--no-stability``, or a file written before it);
    body_damping: the wings' cycle-mean damping of the body per axis against blade elements
    (:class:`~aerobat.symbolic.aero.body_damping.BodyDamping`; None when not analysed, as
    ``hang``).

    JSON (bounds.json, schema_version 1): ``schema_version``, ``channels``, ``G`` (the
    fields of :class:`~aerobat.design.bounds.DisturbanceBound`, ``margin``,
    ``design_G_bar``), ``g3`` (those of :class:`~aerobat.design.bounds.G3Range`),
    ``trim``, ``allocation_rank``, ``toolbox_version``, ``config_hash``, ``spec``,
    ``g_simplified`` (those of :class:`~aerobat.design.simplify.GErrors`; a key added to
    schema_version 1, absent from older files), and for measured bounds only
    ``provenance`` = {``kind``: "measured", ``logs``: [{``name``, ``format``, ``sha256``},
    ...]} (a file without it is from the model, so files written before measured bounds
    existed read unchanged, with the same hash), and ``hang_stability`` (those of
    :class:`HangStability`; a key added to schema_version 1, written by ``aerobat bounds``
    when it analysed the hang), and ``body_damping`` (those of
    :meth:`~aerobat.symbolic.aero.body_damping.BodyDamping.to_json`; a key added to
    schema_version 1, written beside ``hang_stability``).
    """

    channels: tuple[str, ...]
    G: DisturbanceBound
    G_margin: float
    g3: G3Range
    trim: HoverTrim
    allocation_rank: int
    toolbox_version: str
    config_hash: str
    spec: DesignSpec
    g_errors: GErrors | None = None
    provenance: Provenance = Provenance()
    hang: HangStability | None = None
    body_damping: BodyDamping | None = None

    KIND: ClassVar[str] = "bounds"

    @property
    def design_G_bar(self) -> list[float]:
        """The bound on |G| the design uses per channel: G_margin x the identified peak."""
        return (np.array(self.G.peak) * self.G_margin).tolist()

    def to_json(self) -> dict[str, Any]:
        """The content of bounds.json."""
        out: dict[str, Any] = {
            "schema_version": self.SCHEMA_VERSION,
            "channels": list(self.channels),
            "G": asdict(self.G) | {"margin": self.G_margin, "design_G_bar": self.design_G_bar},
            "g3": asdict(self.g3),
            "trim": trim_to_json(self.trim),
            "allocation_rank": self.allocation_rank,
            "toolbox_version": self.toolbox_version,
            "config_hash": self.config_hash,
            "spec": spec_to_json(self.spec),
        }
        if self.g_errors is not None:
            out["g_simplified"] = asdict(self.g_errors)
        if self.provenance.kind != "model":
            out["provenance"] = {"kind": self.provenance.kind, "logs": [asdict(r) for r in self.provenance.logs]}
        if self.hang is not None:
            h = self.hang
            out["hang_stability"] = {
                "multipliers": [list(m) for m in h.multipliers],
                "mode": h.mode,
                "frequency": h.frequency,
                "orbit_residual": h.orbit_residual,
                "method": h.method,
                "spectral_radius": h.spectral_radius,
                "stable": h.stable,
            }
        if self.body_damping is not None:
            out["body_damping"] = self.body_damping.to_json()
        return out

    @classmethod
    def from_json(cls, data: Any, source: str = "bounds.json") -> Bounds:
        """Read bounds.json content (``source``: the file, for the messages); every field is
        checked (types, shapes, finite values, ranges) and every refusal is an
        :class:`~aerobat.errors.ArtefactError` naming the file, the field and the value."""
        f = Fields(data, source)
        f.schema_version(Bounds.SCHEMA_VERSION, "bounds")
        channels = f.texts("channels", len(CHANNELS))
        if channels != CHANNELS:
            raise f.refuse("channels", list(channels), f"must be the guard's coordinates {list(CHANNELS)}")
        n = len(CHANNELS)
        g = f.table("G")
        G = DisturbanceBound(
            frequencies=list(g.numbers("frequencies", lo=0.0)),
            peak=list(g.numbers("peak", n, lo=0.0)),
            p99=list(g.numbers("p99", n, lo=0.0)),
            norm_peak=g.number("norm_peak", lo=0.0),
            method=g.text("method"),
        )
        margin = g.number("margin", lo=1.0)
        stored = list(g.numbers("design_G_bar", n))
        expected = (np.array(G.peak) * margin).tolist()
        if stored != expected:
            raise g.refuse("design_G_bar", stored, f"must be G.margin x G.peak = {expected}")
        g.finish()
        r = f.table("g3")
        g3 = G3Range(
            nominal=list(r.numbers("nominal", n)),
            r_min=list(r.numbers("r_min", n)),
            r_max=list(r.numbers("r_max", n)),
            coupling=list(r.numbers("coupling", n, lo=0.0)),
            method=r.text("method"),
        )
        if not all(v > 0 for v in g3.nominal):
            raise r.refuse("nominal", g3.nominal, "must be 6 numbers > 0 (g_3's diagonal at the trim)")
        if not all(0 < lo <= 1 <= hi for lo, hi in zip(g3.r_min, g3.r_max, strict=True)):
            raise r.refuse("r_min", g3.r_min, f"and r_max = {g3.r_max} must satisfy 0 < r_min <= 1 <= r_max")
        r.finish()
        out = Bounds(
            channels=channels,
            G=G,
            G_margin=margin,
            g3=g3,
            trim=trim_from_json(f.table("trim")),
            allocation_rank=f.integer("allocation_rank", 1, n),
            toolbox_version=f.text("toolbox_version"),
            config_hash=f.text("config_hash"),
            spec=spec_from_json(f.table("spec")),
            g_errors=_g_errors(f.table("g_simplified"), n) if "g_simplified" in f.data else None,
            provenance=_provenance_from_json(f.table("provenance")) if "provenance" in f.data else Provenance(),
            hang=_hang_from_json(f.table("hang_stability")) if "hang_stability" in f.data else None,
            body_damping=_damping_from_json(f.table("body_damping")) if "body_damping" in f.data else None,
        )
        f.finish()
        return out


def _g_errors(f: Fields, n: int) -> GErrors:
    """bounds.json's ``g_simplified`` table."""
    out = GErrors(
        g2_residual=list(f.numbers("g2_residual", n, lo=0.0)),
        g3_ratio_min=list(f.numbers("g3_ratio_min", n, lo=0.0)),
        g3_ratio_max=list(f.numbers("g3_ratio_max", n, lo=0.0)),
        g3_coupling=list(f.numbers("g3_coupling", n, lo=0.0)),
        extra_rate=list(f.numbers("extra_rate", n, lo=0.0)),
        tilt=f.number("tilt", positive=True),
        rate_envelope=list(f.numbers("rate_envelope", 3, lo=0.0)),
        acceleration_envelope=list(f.numbers("acceleration_envelope", 3, lo=0.0)),
        x3_low=list(f.numbers("x3_low", n)),
        x3_high=list(f.numbers("x3_high", n)),
        method=f.text("method"),
    )
    if not all(a <= b for a, b in zip(out.x3_low, out.x3_high, strict=True)):
        raise f.refuse("x3_low", out.x3_low, f"must be <= x3_high = {out.x3_high} entry by entry")
    f.finish()
    return out


def _hang_from_json(f: Fields) -> HangStability:
    """bounds.json's ``hang_stability`` table; ``spectral_radius`` and ``stable`` are
    derived, and checked against the multipliers."""
    raw = f.raw("multipliers", "a non-empty list of [re, im] pairs, largest modulus first")
    ok = (
        isinstance(raw, list)
        and raw
        and all(
            isinstance(m, list) and len(m) == 2 and all(isinstance(v, int | float) and np.isfinite(v) for v in m)
            for m in raw
        )
    )
    if not ok:
        raise f.refuse("multipliers", raw, "must be a non-empty list of finite [re, im] pairs, largest modulus first")
    mods = [float(np.hypot(*m)) for m in raw]
    if any(a < b for a, b in itertools.pairwise(mods)):
        raise f.refuse("multipliers", raw, f"must be sorted by modulus, largest first (moduli {mods})")
    mode = f.text("mode")
    body = tuple(co.COORDINATES[i].name for i in co.BODY)
    if mode not in body:
        raise f.refuse("mode", mode, f"must be one of Aerobat's coordinates {list(body)}")
    h = HangStability(
        multipliers=tuple((float(a), float(b)) for a, b in raw),
        mode=mode,
        frequency=f.number("frequency", positive=True),
        orbit_residual=f.number("orbit_residual", lo=0.0),
        method=f.text("method"),
    )
    rho = f.number("spectral_radius", lo=0.0)
    if not np.isclose(rho, h.spectral_radius, rtol=1e-12, atol=0.0):
        raise f.refuse("spectral_radius", rho, f"must be |multipliers[0]| = {h.spectral_radius}")
    stable = f.raw("stable", "true or false")
    if stable is not h.stable:
        raise f.refuse("stable", stable, f"must be {str(h.stable).lower()} (spectral_radius < 1)")
    f.finish()
    return h


def _provenance_from_json(p: Fields) -> Provenance:
    """The ``provenance`` table: written for measured bounds only (model bounds have none)."""
    kind = p.text("kind")
    if kind != "measured":
        raise p.refuse("kind", kind, 'must be "measured" (bounds from the model carry no provenance table)')
    raw = p.raw("logs", "a list of {name, format, sha256}")
    if not isinstance(raw, list) or not raw:
        raise p.refuse("logs", raw, "must be a non-empty list of {name, format, sha256}: the logs measured")
    logs = []
    for t in p.tables("logs", len(raw)):
        rec = LogRecord(t.text("name"), t.text("format"), t.text("sha256"))
        if not (_SHA256.fullmatch(rec.sha256) or (rec.sha256 == "" and rec.format == "simulation")):
            raise t.refuse(
                "sha256", rec.sha256, "must be 64 lowercase hexadecimal digits (empty only for a simulated log)"
            )
        t.finish()
        logs.append(rec)
    p.finish()
    return Provenance(kind, tuple(logs))


def _damping_from_json(f: Fields) -> BodyDamping:
    """bounds.json's ``body_damping`` table; ``ratio`` and ``rate`` are derived, and checked."""
    n = len(AXES)
    if f.texts("axes", n) != AXES:
        raise f.refuse("axes", f.raw("axes", "a list"), f"must be Aerobat's coordinates {list(AXES)}")
    if f.texts("units", n) != UNITS:
        raise f.refuse("units", f.raw("units", "a list"), f"must be {list(UNITS)}")
    d = BodyDamping(
        model=f.text("model"),
        strip_model=np.array(f.numbers("strip_model", n)),
        blade_element=np.array(f.numbers("blade_element", n, lo=0.0)),
        broadside_coefficient=f.number("broadside_coefficient", lo=0.0),
        body_inertia=np.array(f.numbers("body_inertia", n, lo=0.0)),
    )
    if not np.all(d.body_inertia > 0):
        raise f.refuse("body_inertia", d.body_inertia.tolist(), "must be 6 numbers > 0 [kg, kg m^2]")
    ratio = f.raw("ratio", "6 numbers or null")
    expected = d.to_json()["ratio"]

    def same(a: Any, b: float | None) -> bool:
        return a is None if b is None else isinstance(a, int | float) and bool(np.isclose(a, b, rtol=1e-12))

    if not isinstance(ratio, list) or len(ratio) != n or not all(map(same, ratio, expected)):
        raise f.refuse("ratio", ratio, f"must be strip_model / blade_element = {expected}")
    if not np.allclose(f.numbers("rate", n), d.rate, rtol=1e-12, atol=0.0):
        raise f.refuse("rate", f.raw("rate", "6 numbers"), f"must be strip_model / body_inertia = {d.rate.tolist()}")
    f.text("method")
    f.finish()
    return d
