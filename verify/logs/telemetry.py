"""The flight controller's telemetry CSV (docs/flight_logs.md): one row per control period
with what the onboard law was given and what it returned, so that a replay can feed the
law exactly its inputs. Read (strictly) and write.

Layout: comment lines starting with ``#`` (the first one ``# format: aerobat-telemetry 1``;
``# initial_pose: x y z roll pitch yaw`` the pose given to ``aerobat_init`` [m, rad];
other comment lines are notes), then a header line of ``name [unit]`` columns as in
``timeseries.csv`` (:mod:`aerobat.verify.results`), then one row per period k:

- ``t`` [s, ms or us]: the period's time on the controller's clock;
- ``x_meas`` ... ``yaw_meas`` [m, rad]: y_k given to ``aerobat_step`` (position from
  motion capture, attitude from the IMU);
- ``x_valid`` ... ``yaw_valid`` (no unit): its valid flags, 0 or 1;
- ``gyro_p``, ``gyro_q``, ``gyro_r`` [rad/s]: IMU body rates (optional);
- ``dt`` [s, ms or us]: the dt given to ``aerobat_step``;
- ``x_ref`` ... ``yaw_ref`` [m, rad], ``x_dref`` ... ``yaw_dref`` [m/s, rad/s],
  ``x_ddref`` ... ``yaw_ddref`` [m/s^2, rad/s^2]: r, r' and r'' given to ``aerobat_thrust``
  (after the swing damper's ``aerobat_swing``: its accelerations are in r'' when it is on);
- ``f1`` ... ``fN`` [N]: the thrusts ``aerobat_thrust`` returned;
- ``status`` (no unit, or [bits]): the period's status bits (thrust | step).

Every listed column is required except the gyro; columns of one's own are allowed when
their name starts with ``user_`` (ignored). Values are decimal numbers; ``nan`` (and
``inf``) only in the measurement and gyro columns (the law handles them: the channel
coasts). The time must increase; steps longer than 1.5 times the median period are
reported as time jumps, stretches with a position channel not valid as such, never filled.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from aerobat.symbolic import coordinates as co
from aerobat.verify.logs.errors import LogFormatError
from aerobat.verify.logs.flightlog import FlightLog, Gap, LogSource
from aerobat.verify.logs.motive import sha256

FORMAT = "aerobat-telemetry-csv"
MAGIC = "# format: aerobat-telemetry 1"
AXES = tuple(n.removeprefix("guard_") for n in co.GUARD_NAMES)
TIME_UNITS = {"s": 1.0, "ms": 1e-3, "us": 1e-6}
JUMP_FACTOR = 1.5


def _units(base: tuple[str, str], order: int) -> list[str]:
    suffix = ["", "/s", "/s^2"][order]
    return [(base[0] if co.guard_is_position(k) else base[1]) + suffix for k in range(co.NG)]


def columns(n_thrusters: int) -> list[tuple[str, tuple[str, ...], bool]]:
    """The columns of the format: (name, accepted units, required), in the writer's order."""
    pose = _units(("m", "rad"), 0)
    cols: list[tuple[str, tuple[str, ...], bool]] = [("t", tuple(TIME_UNITS), True)]
    cols += [(f"{a}_meas", (pose[k],), True) for k, a in enumerate(AXES)]
    cols += [(f"{a}_valid", ("",), True) for a in AXES]
    cols += [(f"gyro_{a}", ("rad/s",), False) for a in ("p", "q", "r")]
    cols += [("dt", tuple(TIME_UNITS), True)]
    for order, tag in enumerate(("ref", "dref", "ddref")):
        u = _units(("m", "rad"), order)
        cols += [(f"{a}_{tag}", (u[k],), True) for k, a in enumerate(AXES)]
    cols += [(f"f{i + 1}", ("N",), True) for i in range(n_thrusters)]
    cols += [("status", ("", "bits"), True)]
    return cols


_HEADER = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:\[([^\]]*)\])?\s*$")


def _parse_header(path: Path, line: str, row: int) -> list[tuple[str, str]]:
    out = []
    for j, cell in enumerate(line.rstrip("\r\n").split(",")):
        m = _HEADER.match(cell)
        if not m:
            raise LogFormatError(path, f"{cell!r}: expected a column header 'name [unit]'", row, j + 1)
        out.append((m.group(1), (m.group(2) or "").strip()))
    return out


def read_telemetry(path: str | Path) -> FlightLog:
    """Read a telemetry CSV (module docstring) into a :class:`FlightLog` (``y`` NaN where
    not valid; ``ref`` and ``initial_pose`` as logged).

    Raises
    ------
    LogFormatError
        The file is not in the format: the message names the row, the column and what
        was expected.
    """
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise LogFormatError(path, f"cannot be read as a text file ({e})") from None
    if not lines or lines[0].strip() != MAGIC:
        got = lines[0] if lines else ""
        raise LogFormatError(path, f"starts with {got!r}: expected {MAGIC!r} (an aerobat telemetry CSV)", 1, 1)
    i = 1
    initial_pose = None
    while i < len(lines) and lines[i].startswith("#"):
        key, _, value = lines[i][1:].partition(":")
        if key.strip() == "initial_pose":
            parts = value.replace(",", " ").split()
            try:
                vals = [float(p) for p in parts]
            except ValueError:
                vals = []
            if len(vals) != co.NG:
                raise LogFormatError(
                    path, f"initial_pose {value.strip()!r}: expected 6 numbers x y z roll pitch yaw", i + 1
                )
            initial_pose = np.asarray(vals)
        i += 1
    if i >= len(lines):
        raise LogFormatError(path, "no header line after the comment lines", i + 1)
    head_row = i + 1
    header = _parse_header(path, lines[i], head_row)
    names = [h[0] for h in header]
    n_u = 0
    while f"f{n_u + 1}" in names:
        n_u += 1
    if n_u == 0:
        raise LogFormatError(path, "no thrust column f1 [N]", head_row)
    spec = {name: (units, req) for name, units, req in columns(n_u)}
    where: dict[str, int] = {}
    for j, (name, unit) in enumerate(header):
        if name.startswith("user_"):
            continue
        if name not in spec:
            if re.fullmatch(r"f\d+", name):
                msg = f"thrust column {name} after f{n_u}: expected f1 ... fN numbered without gaps"
            else:
                msg = f"unknown column {name!r}: expected one of {', '.join(spec)} (or a name starting with user_)"
            raise LogFormatError(path, msg, head_row, j + 1, name)
        if name in where:
            raise LogFormatError(
                path, f"column {name!r} appears twice (also column {where[name] + 1})", head_row, j + 1, name
            )
        units = spec[name][0]
        if unit not in units:
            shown = " or ".join(f"[{u}]" if u else "no unit" for u in units)
            raise LogFormatError(path, f"unit [{unit}]: expected {shown}", head_row, j + 1, name)
        where[name] = j
    missing = [n for n, (_, req) in spec.items() if req and n not in where]
    if missing:
        raise LogFormatError(path, f"missing column(s) {', '.join(missing)}", head_row)
    nan_ok = {f"{a}_meas" for a in AXES} | {"gyro_p", "gyro_q", "gyro_r"}
    data_rows = []
    ncol = len(header)
    for r in range(i + 1, len(lines)):
        line = lines[r]
        rown = r + 1
        if not line.strip():
            if any(ln.strip() for ln in lines[r + 1 :]):
                raise LogFormatError(path, "empty line inside the data: expected a row", rown, 1)
            break
        cells = line.split(",")
        if len(cells) != ncol:
            raise LogFormatError(
                path, f"{len(cells)} cells: the header has {ncol} columns", rown, min(len(cells), ncol) + 1
            )
        row_vals = np.empty(ncol)
        for name, j in where.items():
            text = cells[j].strip()
            try:
                v = float(text)
            except ValueError:
                raise LogFormatError(path, f"{text!r} is not a number", rown, j + 1, name) from None
            if not math.isfinite(v) and name not in nan_ok:
                raise LogFormatError(path, f"{text!r}: expected a finite number", rown, j + 1, name)
            if name.endswith("_valid") and v not in (0.0, 1.0):
                raise LogFormatError(path, f"{text!r}: expected a valid flag 0 or 1", rown, j + 1, name)
            if name == "status" and not (v >= 0 and v == int(v)):
                raise LogFormatError(path, f"{text!r}: expected status bits (an integer >= 0)", rown, j + 1, name)
            row_vals[j] = v
        data_rows.append(row_vals)
    if not data_rows:
        raise LogFormatError(path, "no data rows below the header", head_row + 1)
    D = np.asarray(data_rows)
    unit_of = dict(header)

    def col(name: str) -> np.ndarray:
        return D[:, where[name]]

    t = col("t") * TIME_UNITS[unit_of["t"]]
    bad = np.nonzero(np.diff(t) <= 0)[0]
    if len(bad):
        k = int(bad[0]) + 1
        raise LogFormatError(
            path,
            f"time {t[k]!r} s after {t[k - 1]!r} s: expected increasing times",
            head_row + 1 + k,
            where["t"] + 1,
            "t",
        )
    y = np.column_stack([col(f"{a}_meas") for a in AXES])
    valid = np.column_stack([col(f"{a}_valid") for a in AXES])
    gyro = np.column_stack([col(f"gyro_{a}") if f"gyro_{a}" in where else np.full(len(t), np.nan) for a in "pqr"])
    ref = np.column_stack([col(f"{a}_{tag}") for tag in ("ref", "dref", "ddref") for a in AXES])
    u = np.column_stack([col(f"f{k + 1}") for k in range(n_u)])
    src = LogSource(path.name, FORMAT, sha256(path))
    return FlightLog(
        t=t,
        y=np.where(valid > 0, y, np.nan),
        valid=valid,
        u=u,
        status=col("status").astype(int),
        gyro=gyro,
        dt=col("dt") * TIME_UNITS[unit_of["dt"]],
        sources=(src,),
        gaps=find_gaps(t, valid, path.name),
        ref=ref,
        initial_pose=initial_pose,
    )


def find_gaps(t: np.ndarray, valid: np.ndarray, source: str) -> tuple[Gap, ...]:
    """Time jumps (a step > 1.5 median periods) and stretches with a position channel not
    valid, [start, end) on the controller's clock."""
    gaps = []
    if len(t) > 1:
        step = np.diff(t)
        med = float(np.median(step))
        for i in np.nonzero(step > JUMP_FACTOR * med)[0]:
            gaps.append(Gap(float(t[i]), float(t[i + 1]), source, f"time jump ({step[i]:.6g} s, period {med:.6g} s)"))
    bad = np.asarray(~(valid[:, co.GUARD_POSITION] > 0).all(axis=1), bool)
    k, n = 0, len(t)
    end_pad = float(np.median(np.diff(t))) if n > 1 else 0.0
    while k < n:
        if bad[k]:
            j = k
            while j < n and bad[j]:
                j += 1
            gaps.append(
                Gap(float(t[k]), float(t[j]) if j < n else float(t[-1]) + end_pad, source, "position not valid")
            )
            k = j
        else:
            k += 1
    return tuple(sorted(gaps, key=lambda g: g.start))


def _fmt_single(v: float) -> str:
    if not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    return f"{float(np.float32(v)):.9g}"


def write_telemetry(
    path: str | Path, log: FlightLog, *, precision: str = "single", time_unit: str = "us", notes: tuple[str, ...] = ()
) -> None:
    """Write ``log`` as a telemetry CSV (module docstring). ``precision``: ``"single"``
    writes every value as the float32 the firmware holds (9 significant digits, exact for
    float32), ``"double"`` the float64 value exactly (17 digits); ``time_unit``: ``"us"``
    (integer microseconds, the ESP32's ``esp_timer_get_time``), ``"ms"`` or ``"s"``.
    ``log`` needs ``ref``; y is written where valid, ``nan`` elsewhere."""
    if precision not in ("single", "double"):
        raise ValueError(f"precision = {precision!r}: must be 'single' or 'double'")
    if time_unit not in TIME_UNITS:
        raise ValueError(f"time_unit = {time_unit!r}: must be one of {', '.join(TIME_UNITS)}")
    if log.ref is None:
        raise ValueError("the log has no reference (ref): the telemetry format needs r, r' and r''")
    fmt = _fmt_single if precision == "single" else (lambda v: repr(float(v)))
    cols = columns(log.n_thrusters)
    units = {n: (time_unit if n == "t" else "s" if n == "dt" else u[0]) for n, u, _ in cols}
    header = ",".join(f"{n} [{units[n]}]" if units[n] else n for n in units)
    out = [MAGIC]
    if log.initial_pose is not None:
        out.append("# initial_pose: " + " ".join(fmt(v) for v in log.initial_pose))
    out += [f"# {n}" for n in notes]
    out.append(header)
    scale = TIME_UNITS[time_unit]
    y = np.where(log.valid > 0, log.y, np.nan)
    for k in range(len(log.t)):
        tk = log.t[k] / scale
        cells = [str(round(tk)) if time_unit == "us" else repr(float(tk))]
        cells += [fmt(v) for v in y[k]]
        cells += ["1" if v > 0 else "0" for v in log.valid[k]]
        cells += [fmt(v) for v in log.gyro[k]]
        cells.append(fmt(log.dt[k]))
        cells += [fmt(v) for v in log.ref[k]]
        cells += [fmt(v) for v in log.u[k]]
        cells.append(str(int(log.status[k])))
        out.append(",".join(cells))
    Path(path).write_text("\n".join(out) + "\n")


def first_data_line(path: str | Path) -> int:
    """The 1-based line of the first data row of a telemetry file (after the comment lines
    and the header)."""
    n = 0
    with open(path, encoding="utf-8") as fh:
        for line in fh:
            if not line.startswith("#"):
                break
            n += 1
    return n + 2
