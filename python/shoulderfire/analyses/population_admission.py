"""Which fits a population admits: only those that passed their own checks, of one model
and one set of fields. A fit's record (``CalibrationResult.to_dict()``, or its
``calibrate --json`` file) carries what its checks found: it did not converge, it does not
describe its data (the chi-square against the stated noise, the runs test of its residuals,
a residual RMS above a quarter of a channel's: most often a unit slip), a value ended on a
bound of the search, a value the data cannot identify, a value outside its field's plausible
range (docs/inputs.md: a unit slip, K2 typed per degree), or a Wald interval more than 30 % off
its profile-likelihood interval (the covariance a population takes would be wrong). A flagged fit, or one of another
model or other fields than the others, is refused by name, or admitted only when the caller
names it in ``accept_flagged``; the population then records it and why.
"""
from __future__ import annotations

from collections import Counter
from typing import Any, Dict, List, Mapping, Sequence, Tuple

from ..util import plausible
from ..util.errors import InputError
from .profile import WALD_TOLERANCE


def fit_flags(record: Mapping[str, Any]) -> List[str]:
    """What a fit's own record marks as wrong with it, one phrase each (empty: it passed)."""
    flags = []
    if record.get("success") is False:
        flags.append(f"did not converge ({record.get('message', 'no message')})")
    misfit = record.get("misfit") or ""
    if misfit:
        flags.append(f"misfit: {misfit}")
    systematic = (record.get("quality") or {}).get("systematic") or []
    if systematic and "systematic residuals" not in misfit:
        flags.append(f"systematic residuals (runs test) in {', '.join(systematic)}")
    at_bound = record.get("at_bound") or {}
    if at_bound:
        flags.append("on a bound of the search: " + ", ".join(f"{n} ({side})" for n, side in at_bound.items()))
    if record.get("identifiable") is False:
        flags.append("not identifiable (a standard error is inf)")
    odd = [f"{n} = {v:.4g} {plausible.PLAUSIBLE[n].unit}" for n, v in (record.get("values") or {}).items()
           if isinstance(v, (int, float)) and plausible.outside(n, float(v), full=True)]
    if odd:
        flags.append(f"outside the plausible range (a unit slip?): {', '.join(odd)}")
    off = [n for n, p in (record.get("profiles") or {}).items() if p.get("disagrees")]
    if off:
        flags.append(f"the Wald interval of {', '.join(off)} is more than {100 * WALD_TOLERANCE:g} % off its "
                     "profile (its covariance misstates the uncertainty)")
    return flags


def _kind(record: Mapping[str, Any], order: Sequence[str]) -> Tuple[str, Tuple[str, ...]]:
    """(model label, fitted fields without the offsets) of a fit."""
    from .fit_problem import is_offset

    return str(record.get("model", "unknown model")), tuple(sorted(n for n in order if not is_offset(n)))


def admit(fits: Sequence[Tuple[str, Sequence[str], Mapping[str, Any]]],
          accept_flagged: Sequence[str] = ()) -> Dict[str, List[str]]:
    """Check ``fits`` given as (label, fitted names, record) for a population: each must
    have passed its own checks and be of the model and fields most of them share. Returns
    label -> flags of the flagged fits admitted because ``accept_flagged`` names them (by
    label); refuses any other flagged fit, naming every one and why."""
    labels = [f[0] for f in fits]
    unknown = [a for a in accept_flagged if a not in labels]
    if unknown:
        raise InputError(f"`accept_flagged` names {unknown}, which are not among the fits ({', '.join(labels)})",
                         field="accept_flagged")
    kinds = [_kind(rec, order) for _, order, rec in fits]
    (model, fields), _ = Counter(kinds).most_common(1)[0]
    flagged: Dict[str, List[str]] = {}
    for (label, _, rec), (m, f) in zip(fits, kinds):
        flags = fit_flags(rec)
        if m != model:
            flags.append(f"model {m!r} against the others' {model!r}")
        if f != fields:
            flags.append(f"fitted {', '.join(f) or 'no field'} against the others' {', '.join(fields)}")
        if flags:
            flagged[label] = flags
    refused = {k: v for k, v in flagged.items() if k not in accept_flagged}
    if refused:
        listing = "; ".join(f"{k}: {'; '.join(v)}" for k, v in refused.items())
        raise InputError(f"{len(refused)} of the {len(fits)} fits did not pass their own checks, so a population of "
                         f"them would carry their errors: {listing}. Refit them, leave them out, or admit each by "
                         "name (accept_flagged=[...], CLI --accept-flagged NAME), which the population records",
                         field="fits")
    return flagged
