"""Measured restitution data: the rules they must obey and the CSV file that holds them.

A data set is one row per collision: the approach speed ``velocity`` (the
relative normal speed before the grains interact, the paper's v_i^inf; for a
grain on a wall its own speed), the coefficient of restitution ``e`` (eq. 16a:
separation speed over approach speed, exactly 0 for a pair that stuck) and,
optionally, ``sigma``, the standard uncertainty of that ``e``.

Rules (the same for arrays given in Python and for a CSV file):

- ``velocity`` finite and > 0 (a speed, distance/time);
- ``e`` finite and in [0, 1.5] (above 1 only through measurement noise);
- ``sigma`` finite and > 0;
- at least :data:`MIN_POINTS` rows (three parameters are fitted, and one more
  row is needed to estimate the scatter).

The CSV format: comma-separated, a header line naming the columns
(``velocity`` and ``e`` required, ``sigma`` optional, other columns ignored,
names case-insensitive), one collision per line. Lines starting with ``#``
and blank lines are skipped, so a file can say where its numbers come from.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["RestitutionData", "check_data", "read_csv", "relative_sigma", "MIN_POINTS", "E_MAX",
           "E_RESOLUTION", "COLUMNS"]

#: fewest collisions a calibration accepts: 3 parameters plus one degree of freedom
MIN_POINTS = 4
#: largest accepted restitution coefficient (measurement noise can push e above 1)
E_MAX = 1.5
#: resolution of a measured e: no collision test measures e better than this (used as the
#: smallest uncertainty of e: :func:`relative_sigma`, and the calibration's scatter floor)
E_RESOLUTION = 1e-3
#: required and optional CSV columns
COLUMNS = ("velocity", "e")
OPTIONAL = ("sigma",)


@dataclass(frozen=True)
class RestitutionData:
    """Checked data: 1-d float arrays of equal length; ``sigma`` None if not given."""

    velocity: np.ndarray
    e: np.ndarray
    sigma: np.ndarray | None = None
    source: str = "arrays"

    @property
    def stuck(self) -> np.ndarray:
        """Collisions where the pair stayed together (e == 0)."""
        return self.e == 0.0

    def __len__(self) -> int:
        return int(self.velocity.size)


def _check_value(name, x, where="", label=None):
    """One number of column ``name`` against its rule; returns it or raises ValueError
    ``"{where}{label} (x) must ..."`` (label defaults to the column name)."""
    said = f"{where}{label or name} ({x!r})"
    if not math.isfinite(x):
        raise ValueError(f"{said} must be a finite number")
    if name == "velocity" and not x > 0.0:
        raise ValueError(f"{said} must be > 0: an approach speed, distance/time")
    if name == "e" and not 0.0 <= x <= E_MAX:
        raise ValueError(f"{said} must be in [0, {E_MAX:g}]: a coefficient of restitution, "
                         "0 for a pair that stuck")
    if name == "sigma" and not x > 0.0:
        raise ValueError(f"{said} must be > 0: the standard uncertainty of e")
    return x


def check_data(velocity, e, sigma=None, source="arrays") -> RestitutionData:
    """Check ``velocity``, ``e`` (and ``sigma``) against the rules of this module.

    Parameters
    ----------
    velocity : array_like
        Approach speeds v_i^inf, distance/time, > 0.
    e : array_like
        Coefficients of restitution (eq. 16a), in [0, 1.5]; 0 where the pair stuck.
    sigma : float or array_like, optional
        Standard uncertainty of each ``e`` (> 0); a scalar applies to all.

    Returns
    -------
    RestitutionData

    Raises
    ------
    ValueError
        Naming the array, the index, the value and the rule.
    """
    arrays = {}
    for name, x in (("velocity", velocity), ("e", e)):
        try:
            a = np.asarray(x, dtype=float)
        except (TypeError, ValueError) as err:
            raise ValueError(f"{name} must be an array of numbers ({err})") from None
        if a.ndim != 1:
            raise ValueError(f"{name} must be one-dimensional, got shape {a.shape}")
        arrays[name] = a
    n = arrays["velocity"].size
    if arrays["e"].size != n:
        raise ValueError(f"velocity and e must have the same length ({n} and "
                         f"{arrays['e'].size})")
    if sigma is not None:
        s = np.asarray(sigma, dtype=float)
        if s.ndim == 0:
            s = np.full(n, float(s))
        if s.shape != (n,):
            raise ValueError(f"sigma must be a number or an array of length {n}, "
                             f"got shape {s.shape}")
        arrays["sigma"] = s
    for name, a in arrays.items():
        for i, x in enumerate(a):
            _check_value(name, float(x), label=f"{name}[{i}]")
    if n < MIN_POINTS:
        raise ValueError(f"{n} collisions given: a calibration fits 3 parameters "
                         f"(eta, beta, v_p) and needs at least {MIN_POINTS} points")
    if np.all(arrays["e"] == 0.0):
        raise ValueError(f"every one of the {n} collisions stuck (e = 0): sticking points "
                         "bound the window [chi_c1, chi_c2] (eqs. 31, 35) but cannot fix "
                         "eta, beta and v_p; add collisions that rebound")
    return RestitutionData(arrays["velocity"], arrays["e"], arrays.get("sigma"), source)


def relative_sigma(e, rel, floor=E_RESOLUTION):
    """Uncertainties proportional to e, ``max(rel * e, floor)``; ``floor`` for a stuck point.

    The floor (default :data:`E_RESOLUTION`) keeps a tiny e near a window edge from
    being weighted as if it were known to 1% of itself, and gives the sticking
    points, whose e = 0 is as certain as the test can tell, the test's resolution.

    Parameters
    ----------
    e : array_like
        Coefficients of restitution.
    rel : float
        Relative uncertainty, > 0 (0.01 for 1%).
    floor : float
        Smallest uncertainty, > 0.
    """
    e = np.asarray(e, dtype=float)
    for name, x in (("rel", rel), ("floor", floor)):
        if not (x > 0.0 and math.isfinite(x)):
            raise ValueError(f"{name} ({x!r}) must be a finite number > 0")
    return np.maximum(rel * e, floor)


def read_csv(path) -> RestitutionData:
    """Read a CSV file of collisions (module docstring: the format and the rules).

    Raises
    ------
    ValueError
        With the file name, the line number, the column and the rule broken:
        a missing file or column, a row with the wrong number of fields, a
        field that is not a number, a negative speed, ``e`` outside [0, 1.5].
    """
    path = str(path)
    try:
        with open(path, encoding="utf-8-sig", newline="") as fh:
            lines = fh.read().splitlines()
    except OSError as err:
        raise ValueError(f"cannot read the data file {path!r}: {err.strerror}") from None
    except UnicodeDecodeError:
        raise ValueError(f"{path}: not a text file (expected comma-separated "
                         "columns velocity,e)") from None
    header, where, rows = None, None, []
    for number, line in enumerate(lines, start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        fields = [f.strip() for f in next(csv.reader([line]))]
        at = f"{path}, line {number}: "
        if header is None:
            header, where = _header(fields, at), number
            continue
        if len(fields) != len(header):
            raise ValueError(f"{at}{len(fields)} fields, but the header (line {where}) names "
                             f"{len(header)} columns ({','.join(header)})")
        rows.append({name: _number(name, fields[i], at) for i, name in enumerate(header)
                     if name in COLUMNS + OPTIONAL})
    if header is None:
        raise ValueError(f"{path}: no header line: the file must start with a line naming "
                         "the columns, e.g. 'velocity,e'")
    if not rows:
        raise ValueError(f"{path}: no data rows after the header (line {where})")
    velocity = [r["velocity"] for r in rows]
    e = [r["e"] for r in rows]
    sigma = [r["sigma"] for r in rows] if "sigma" in header else None
    try:
        return check_data(velocity, e, sigma, source=path)
    except ValueError as err:
        raise ValueError(f"{path}: {err}") from None


def _header(fields, at):
    names = [f.lower() for f in fields]
    if all(_is_number(f) for f in fields if f):
        raise ValueError(f"{at}expected a header line naming the columns (velocity,e), "
                         f"got numbers: {','.join(fields)}")
    seen = set()
    for name in names:
        if name in seen:
            raise ValueError(f"{at}column {name!r} appears twice in the header")
        seen.add(name)
    missing = [c for c in COLUMNS if c not in names]
    if missing:
        raise ValueError(f"{at}the header ({','.join(fields)}) has no column "
                         f"{' or '.join(repr(m) for m in missing)}; required columns: "
                         f"{','.join(COLUMNS)} (optional: {','.join(OPTIONAL)})")
    return names


def _is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def _number(name, text, at):
    try:
        x = float(text)
    except ValueError:
        raise ValueError(f"{at}{name} ({text!r}) is not a number") from None
    return _check_value(name, x, at)
