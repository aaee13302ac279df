"""design.json as a typed, frozen object (:class:`Design`), checked when read."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, ClassVar

import numpy as np

from aerobat.design.artefacts.base import JsonArtefact
from aerobat.design.artefacts.bounds import CHANNELS
from aerobat.design.artefacts.check import check_channel
from aerobat.design.artefacts.fields import Fields
from aerobat.design.artefacts.observer import ChannelDesign, plain
from aerobat.design.artefacts.spec import spec_from_json, spec_to_json
from aerobat.design.artefacts.trim import trim_from_json, trim_to_json
from aerobat.design.controller import Structure
from aerobat.design.simplify import G2_RESIDUAL, GCheck, uses_of, verdicts
from aerobat.design.spec import DesignSpec
from aerobat.design.trim import HoverTrim
from aerobat.errors import ArtefactError


@dataclass(frozen=True)
class ControllerDesign:
    """The ESO-compensated PD controller: ``structure`` (from the allocation rank); Kp
    [1/s^2] and Kd [1/s] per channel (6 each); how they were chosen (``method``); the
    largest real part of the closed loop's eigenvalues with the observer per channel
    [1/s], over the thrust-coefficient scales ``thrust_vertices``; the integral action
    (:mod:`aerobat.design.controller`): Ki [1/s^3] per channel (0: none; a design.json
    without it has none). The integral's band and clamp are the spec's (``integral_band``,
    ``integral_limit``): design.json's controller table repeats them beside Ki, and reading
    refuses a table whose values are not the spec's."""

    structure: Structure
    Kp: np.ndarray
    Kd: np.ndarray
    method: str
    closed_loop_max_real_eig: tuple[float, ...]
    thrust_vertices: tuple[float, ...]
    Ki: np.ndarray = field(default_factory=lambda: np.zeros(len(CHANNELS)))

    def to_json(self, spec: DesignSpec) -> dict[str, Any]:
        """The ``controller`` table of design.json; ``spec``: the design's (the integral's band
        and clamp, written beside Ki)."""
        return {
            "structure": self.structure.value,
            "Kp": self.Kp.tolist(),
            "Kd": self.Kd.tolist(),
            "method": self.method,
            "closed_loop_max_real_eig": [plain(v) for v in self.closed_loop_max_real_eig],
            "thrust_vertices": [plain(v) for v in self.thrust_vertices],
        } | (  # written only with integral action: a file without it reads as none
            {
                "Ki": self.Ki.tolist(),
                "integral_band": plain(spec.integral_band),
                "integral_limit": plain(spec.integral_limit),
            }
            if np.any(self.Ki)
            else {}
        )

    @staticmethod
    def from_json(f: Fields, spec: DesignSpec) -> ControllerDesign:
        """The ``controller`` table; its integral band and clamp, when there, must be ``spec``'s."""
        names = [s.value for s in Structure]
        structure = f.text("structure")
        if structure not in names:
            raise f.refuse("structure", structure, f"must be one of {', '.join(names)}")
        n = len(CHANNELS)
        out = ControllerDesign(
            structure=Structure(structure),
            Kp=f.array("Kp", (n,)),
            Kd=f.array("Kd", (n,)),
            method=f.text("method"),
            closed_loop_max_real_eig=f.numbers("closed_loop_max_real_eig", n),
            thrust_vertices=f.numbers("thrust_vertices", lo=0.0),
            # the integral action came later: a file without it has none
            Ki=f.array("Ki", (n,)) if "Ki" in f.data else np.zeros(n),
        )
        for key in ("integral_band", "integral_limit"):  # written beside Ki: the spec's
            if key in f.data and f.number(key, positive=True) != getattr(spec, key):
                raise f.refuse(key, f.data[key], f"must be the spec's {key} = {getattr(spec, key)!r}")
        if not np.all(out.Ki >= 0):
            raise f.refuse("Ki", out.Ki.tolist(), f"must be {n} gains >= 0")
        for key in ("Kp", "Kd"):
            if not np.all(getattr(out, key) > 0):
                raise f.refuse(key, getattr(out, key).tolist(), f"must be {n} gains > 0")
        if not max(out.closed_loop_max_real_eig) < 0:
            raise f.refuse(
                "closed_loop_max_real_eig", list(out.closed_loop_max_real_eig), "must all be < 0 (a stable loop)"
            )
        f.finish()
        return out


@dataclass(frozen=True, eq=False)
class Design(JsonArtefact):
    """What ``aerobat design`` makes and the code generator and the simulator take.

    toolbox_version, config_hash: what made it, for which configuration; sample_time
    T_s [s]; spec: the design spec; trim: the hover trim of the bounds; observer: one
    :class:`~aerobat.design.artefacts.observer.ChannelDesign` per guard coordinate
    (:data:`~aerobat.design.artefacts.bounds.CHANNELS`, in that order); controller;
    law_g: which g the onboard law evaluates per channel and the check that says why
    (:class:`~aerobat.design.simplify.GCheck`; None in a file written before it: the
    exact g everywhere).

    JSON (design.json, schema_version 1): ``schema_version``, ``toolbox_version``,
    ``config_hash``, ``sample_time``, ``spec``, ``trim``, ``observer``, ``controller``,
    and ``law_g`` (a key added to schema_version 1, absent from older files).
    Reading it (:meth:`from_json`, :meth:`load`) checks every field and every certificate
    (:mod:`aerobat.design.artefacts.check`: the discrete ones re-checked in full, the
    continuous ones cheaply), and re-computes law_g's verdicts from its numbers.
    """

    toolbox_version: str
    config_hash: str
    sample_time: float
    spec: DesignSpec
    trim: HoverTrim
    observer: tuple[ChannelDesign, ...]
    controller: ControllerDesign
    law_g: GCheck | None = None

    KIND: ClassVar[str] = "design"

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(ch.channel for ch in self.observer)

    @property
    def discrete_gains(self) -> np.ndarray:
        """(6, 3): the discrete observer's L = [beta_1, beta_2, beta_3] per channel."""
        return np.array([ch.discrete.L for ch in self.observer], float)

    @property
    def g_uses(self) -> tuple[str, ...]:
        """Per channel ``"simplified"`` or ``"exact"``: the g the onboard law evaluates."""
        return tuple(self.law_g.uses) if self.law_g is not None else ("exact",) * len(self.observer)

    def to_json(self) -> dict[str, Any]:
        """The content of design.json."""
        out: dict[str, Any] = {
            "schema_version": self.SCHEMA_VERSION,
            "toolbox_version": self.toolbox_version,
            "config_hash": self.config_hash,
            "sample_time": plain(self.sample_time),
            "spec": spec_to_json(self.spec),
            "trim": trim_to_json(self.trim),
            "observer": [ch.to_json() for ch in self.observer],
            "controller": self.controller.to_json(self.spec),
        }
        if self.law_g is not None:
            out["law_g"] = asdict(self.law_g)
        return out

    @classmethod
    def from_json(cls, data: Any, source: str = "design.json") -> Design:
        """Read design.json content (``source``: the file, for the messages). Every field is
        checked (types, shapes, finite values, ranges, the guard's channels in order, the
        sample time the same everywhere), then every certificate
        (:func:`~aerobat.design.artefacts.check.check_channel`); a refusal is an
        :class:`~aerobat.errors.ArtefactError` naming the file, the field and the value."""
        f = Fields(data, source)
        f.schema_version(Design.SCHEMA_VERSION, "design")
        toolbox_version, config_hash = f.text("toolbox_version"), f.text("config_hash")
        sample_time = f.number("sample_time", positive=True)
        spec = spec_from_json(f.table("spec"))
        if sample_time != spec.sample_time:
            raise f.refuse("sample_time", sample_time, f"must equal spec.sample_time = {spec.sample_time!r}")
        trim = trim_from_json(f.table("trim"))
        tables = f.tables("observer", len(CHANNELS))
        observer = tuple(ChannelDesign.from_json(t) for t in tables)
        for t, ch, name in zip(tables, observer, CHANNELS, strict=True):
            if ch.channel != name:
                raise t.refuse("channel", ch.channel, f"must be {name!r} (the guard's coordinates {list(CHANNELS)})")
            if ch.discrete.Ts != sample_time:
                raise ArtefactError(
                    f"{source}: {t.path}.discrete.Ts = {ch.discrete.Ts!r}: must equal sample_time = {sample_time!r}"
                )
        controller = ControllerDesign.from_json(f.table("controller"), spec)
        law_g = _law_g(f.table("law_g"), spec.law_g) if "law_g" in f.data else None
        if law_g is not None and law_g.G_bar_from_bounds is not None:
            for ch, g0 in zip(observer, law_g.G_bar_from_bounds, strict=True):
                if not ch.spec.G_bar >= g0 * (1 - 1e-12):
                    raise ArtefactError(
                        f"{source}: observer {ch.channel!r}: spec.G_bar = {ch.spec.G_bar!r} below "
                        f"law_g.G_bar_from_bounds = {g0!r}: the design may widen the bounds' G, never narrow it"
                    )
        f.finish()
        for t, ch in zip(tables, observer, strict=True):
            check_channel(ch, spec.disk_radius, source, t.path)
        return Design(toolbox_version, config_hash, sample_time, spec, trim, observer, controller, law_g)


def _law_g(f: Fields, law: str) -> GCheck:
    """design.json's ``law_g`` table: its verdicts and the channels' g re-computed from its
    numbers and the spec's ``law_g`` (a verdict or a choice that does not follow is refused)."""
    n = len(CHANNELS)
    c = GCheck(
        law=f.text("law"),
        uses=list(f.texts("uses", n)),
        g2_residual=list(f.numbers("g2_residual", n, lo=0.0)),
        g2_residual_limit=f.number("g2_residual_limit", positive=True),
        g3_ratio_low=list(f.numbers("g3_ratio_low", n, lo=0.0)),
        g3_ratio_high=list(f.numbers("g3_ratio_high", n, lo=0.0)),
        r_min=list(f.numbers("r_min", n, lo=0.0)),
        r_max=list(f.numbers("r_max", n, lo=0.0)),
        g3_coupling=list(f.numbers("g3_coupling", n, lo=0.0)),
        g3_coupling_certified=list(f.numbers("g3_coupling_certified", n, lo=0.0)),
        extra_rate=list(f.numbers("extra_rate", n, lo=0.0)),
        extra_rate_budget=list(f.numbers("extra_rate_budget", n, lo=0.0)),
        verdict=list(f.texts("verdict", n)),
        envelope=f.text("envelope"),
        G_bar_from_bounds=list(f.numbers("G_bar_from_bounds", n, lo=0.0)) if "G_bar_from_bounds" in f.data else None,
    )
    if c.law != law:
        raise f.refuse("law", c.law, f"must be the spec's law_g = {law!r}")
    if c.g2_residual_limit != G2_RESIDUAL:
        raise f.refuse("g2_residual_limit", c.g2_residual_limit, f"must be {G2_RESIDUAL!r} (this toolbox's limit)")
    expected = verdicts(c)
    if c.verdict != expected:
        raise f.refuse("verdict", c.verdict, f"does not follow from the numbers: they give {expected}")
    if c.uses != uses_of(law, c.verdict):
        raise f.refuse("uses", c.uses, f"must be {uses_of(law, c.verdict)} (law {law!r} and the verdicts)")
    f.finish()
    return c
