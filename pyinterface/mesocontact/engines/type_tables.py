"""Per-type-pair coefficient tables of the reference engine.

``pair_coeff I J`` in Python: :func:`type_tables` turns one :class:`Params`
or a ``{(ti, tj): Params}`` dict into tables indexed by the flat type-pair
index ``tp = a * ntypes + b`` (a, b the rank of the types), mixing unset
``I != J`` pairs from ``I I`` and ``J J`` with :meth:`Params.mixed`
(docs/model.md sec. 2.2).  Pairs are split into one law group per
(unloading, adhesion) mode, since one call of
:func:`mesocontact.law.contact_force` takes one mode; :func:`pair_groups`
gathers the coefficients of a neighbour list's pairs group by group, and those
of the optional springs (tangential friction, rolling and twisting
resistance) that some type pair has.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .. import law
from ..params import Params

__all__ = ["Group", "PairSprings", "TypeTables", "pair_groups", "type_tables"]

# the optional springs: name, the Params field that says it is on, the coefficient builder
_SPRINGS = (("tangential", "kt", law.tangential_coeffs),
            ("rolling", "kr", law.rolling_coeffs),
            ("twisting", "ko", law.twisting_coeffs))


class Group(NamedTuple):
    """Candidate pairs that share one (unloading, adhesion) mode."""

    sel: np.ndarray | None   # positions in the candidate list (None: all)
    coeffs: law.Coeffs


class PairSprings(NamedTuple):
    """Coefficients of the optional springs of some pairs (None: no pair has it)."""

    tang: law.TangentialCoeffs | None
    roll: law.RollingCoeffs | None
    twist: law.TwistingCoeffs | None


class TypeTables(NamedTuple):
    """The coefficient tables of one engine (see :func:`type_tables`)."""

    tidx: np.ndarray          # (N,) rank of each atom's type
    ntypes: int
    pair_params: dict         # {(ti, tj): Params} for ti <= tj, mixed where unset
    tp_da: np.ndarray         # delta_a per flat type pair (0 without adhesion)
    da_max: float             # largest |delta_a|
    damped: bool              # some type pair has normal damping
    friction: bool            # some type pair has tangential friction
    rolling: bool             # ... rolling resistance
    twisting: bool            # ... twisting resistance
    springs: dict             # per spring name: (one coefficient set for all pairs, None)
    #                           or (None, Params per flat type pair; rows without it: zeros)
    tp_group: np.ndarray      # law group of each flat type pair
    group_tables: list        # per group: (scalar Coeffs, None) or (None, Params table)


def _table(params, utypes):
    nt = len(utypes)
    if isinstance(params, Params):
        return {(a, b): params for a in range(nt) for b in range(a, nt)}
    if not isinstance(params, dict):
        raise ValueError(f"params: expected Params or dict, got {type(params).__name__}")
    given = {}
    for key, p in params.items():
        ti, tj = (int(t) for t in key)
        if not isinstance(p, Params):
            raise ValueError(f"params[{key}]: expected a Params, got {type(p).__name__}")
        k = (min(ti, tj), max(ti, tj))
        if k in given and given[k] != p:
            raise ValueError(f"params: pair {k} given twice with different values")
        given[k] = p
    table = {}
    for a in range(nt):
        for b in range(a, nt):
            ta, tb = int(utypes[a]), int(utypes[b])
            if (ta, tb) in given:
                table[a, b] = given[ta, tb]
                continue
            if (ta, ta) not in given or (tb, tb) not in given:
                raise ValueError(
                    f"params: no coefficients for type pair ({ta}, {tb}); "
                    f"set it, or set both ({ta}, {ta}) and ({tb}, {tb}) to mix")
            try:
                table[a, b] = given[ta, ta].mixed(given[tb, tb])
            except ValueError as err:
                raise ValueError(
                    f"params: type pair ({ta}, {tb}) cannot be mixed: {err}") from None
    return table


def type_tables(types, params) -> TypeTables:
    """Coefficient tables for atoms of ``types`` with ``params`` (Params or dict)."""
    utypes = np.unique(types)
    nt = len(utypes)
    table = _table(params, utypes)
    # flat type-pair index tp = a * nt + b (symmetric); one law group per mode pair
    plist = [None] * (nt * nt)
    for (a, b), p in table.items():
        plist[a * nt + b] = plist[b * nt + a] = p
    tp_da = np.array([p.delta_a for p in plist])
    springs = {}
    for name, field, build in _SPRINGS:
        if any(getattr(p, field) is not None for p in plist):
            same = all(getattr(p, name) == getattr(plist[0], name) for p in plist)
            springs[name] = (build(plist[0]), None) if same else (None, plist)
    modes = sorted({(p.unloading, p.adhesion) for p in plist})
    tp_group = np.array([modes.index((p.unloading, p.adhesion)) for p in plist])
    # per group: scalar coefficients if all its type pairs agree, else a
    # type-pair table (other groups' rows filled in, never gathered)
    group_tables = []
    for m in modes:
        rows = [p for p in plist if (p.unloading, p.adhesion) == m]
        if all(p == rows[0] for p in rows):
            group_tables.append((law.coeffs(rows[0]), None))
        else:
            table_g = [p if (p.unloading, p.adhesion) == m else rows[0] for p in plist]
            group_tables.append((None, table_g))
    return TypeTables(
        tidx=np.searchsorted(utypes, types), ntypes=nt,
        pair_params={(int(utypes[a]), int(utypes[b])): p for (a, b), p in table.items()},
        tp_da=tp_da, da_max=float(np.max(np.abs(tp_da))),
        damped=any(p.damping != 0.0 for p in plist), friction="tangential" in springs,
        rolling="rolling" in springs, twisting="twisting" in springs, springs=springs,
        tp_group=tp_group, group_tables=group_tables)


def pair_groups(tt: TypeTables, tp):
    """Law groups and spring coefficients of pairs with flat type-pair indices ``tp``.

    Returns
    -------
    groups : tuple of Group
    springs : PairSprings
    """
    grp = tt.tp_group[tp]
    groups = []
    for g, (c, table_g) in enumerate(tt.group_tables):
        sel = None if len(tt.group_tables) == 1 else np.flatnonzero(grp == g)
        if table_g is not None:
            c = law.coeffs(table_g, tp if sel is None else tp[sel])
        groups.append(Group(sel, c))
    coeffs = []
    for name, _, build in _SPRINGS:
        one, table = tt.springs.get(name, (None, None))
        coeffs.append(one if table is None else build(table, tp))
    return tuple(groups), PairSprings(*coeffs)
