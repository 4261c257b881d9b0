"""Verdicts of the thesis' comparison claims: one robot, and many.

A comparison claim says that one controller's max errors are smaller than
another's, per axis [e_x, e_y, e_z, e_φx, e_φy, e_φz]: "OC's errors are
1.4-3.5x smaller than BD's". Its ratios are worse / better per axis
(how many times smaller the better row is), and it has a range [lo, hi]
(the thesis' stated range, or the range of the thesis' own table ratios) and
the number of axes it needs (`min_axes`: 6 for "on every axis", 4 for
"on most axes").

One robot (one seed, ratio_claim): three levels,

  CONFIRMED      "confirmed, within the thesis' range": the better row is
                 smaller (ratio > 1) on >= min_axes axes, and >= min_axes
                 axes lie inside [lo, hi] (the bounds included);
  DIRECTION      "direction confirmed, magnitude outside it": smaller on
                 >= min_axes axes, but fewer inside the range;
  NOT_CONFIRMED  "not confirmed": smaller on fewer axes, or a run missing or
                 failed (see below).

Missing values (NaN, None: a run that failed, an axis not measured) never
count as holding. A run whose status is not "ok" fails the claim: it is not
confirmed, and its reason names the run and its status. That holds for a
worse run that diverged ("unstable") too: these claims are about the size of
errors, which a diverged run does not have, and a divergence counts as
evidence only for claims about instability (contact_tables' Fig. 8.3,
gain_vibration's "BD vibrates").

Many robots (one outcome per uncertainty seed, seed_verdict): the fraction
of seeds where the direction holds and where the magnitude holds, each with
its 95 % Wilson score interval, and per axis the median, 5th and 95th
percentiles of the ratio (over the seeds where both runs finished). Levels:

  CONFIRMED      the direction holds on most robots (Wilson lower bound of
                 its fraction > 0.5) and the median ratio lies inside
                 [lo, hi] on >= min_axes axes;
  DIRECTION      the direction holds on most robots, the medians do not;
  NOT_CONFIRMED  otherwise.

With a single seed the verdict is that robot's (ratio_claim). With 30 seeds
"most robots" needs 21 or more (Wilson lower bound of 21/30 = 0.52).
"""

import dataclasses as dc
import math

import numpy as np

CONFIRMED = "confirmed, within the thesis' range"
DIRECTION = "direction confirmed, magnitude outside it"
NOT_CONFIRMED = "not confirmed"
LEVELS = (CONFIRMED, DIRECTION, NOT_CONFIRMED)
Z_95 = 1.959963984540054  # the standard normal's 97.5 % quantile
REL_TOL = 1e-9  # a ratio at a bound (up to rounding) is inside
MOST = 0.5  # "most robots": the Wilson lower bound above this fraction


def wilson_interval(successes, n, z=Z_95):
    """The Wilson score interval (lo, hi) of a binomial fraction
    successes / n; (0, 1) for n = 0 (no information)."""
    if n <= 0:
        return 0.0, 1.0
    if not 0 <= successes <= n:
        raise ValueError(f"successes = {successes}: allowed 0 ... n = {n}")
    p = successes / n
    denominator = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def _floats(values):
    return np.array([np.nan if v is None else v for v in values], dtype=float)


def inside(values, lo, hi, rel_tol=REL_TOL):
    """Per value: lo <= v <= hi, the bounds included up to rel_tol; False for
    NaN and infinities."""
    v = _floats(values)
    with np.errstate(invalid="ignore"):
        return np.isfinite(v) & (v >= lo * (1 - rel_tol)) & (v <= hi * (1 + rel_tol))


def ratios(better, worse):
    """worse / better per axis; NaN where either is missing or better is not
    > 0."""
    b, w = _floats(better), _floats(worse)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = w / b
    r[~(np.isfinite(b) & np.isfinite(w) & (b > 0))] = np.nan
    return r


@dc.dataclass
class RatioOutcome:
    """A comparison claim on one robot."""
    ratios: list
    axes_smaller: int
    axes_inside: int
    direction: bool
    magnitude: bool
    level: str
    reason: str = ""

    @property
    def confirmed(self):
        return self.level == CONFIRMED

    def as_dict(self):
        return {"ratios": [None if not math.isfinite(r) and not math.isinf(r)
                           else r for r in self.ratios],
                "axes_smaller": self.axes_smaller,
                "axes_inside": self.axes_inside, "direction": self.direction,
                "magnitude": self.magnitude, "verdict": self.level,
                "confirmed": self.confirmed, "reason": self.reason}


def ratio_claim(better, worse, lo, hi, *, min_axes=6, better_status="ok",
                worse_status="ok"):
    """The outcome of "better's errors are lo-hi times smaller than worse's
    on >= min_axes axes" for one robot (module doc)."""
    n = len(better)
    if better_status != "ok":
        reason = f"the better run is {better_status or 'missing'}"
        return RatioOutcome([math.nan] * n, 0, 0, False, False, NOT_CONFIRMED,
                            reason)
    if worse_status != "ok":
        reason = ("the worse run diverged: no errors to compare (a claim "
                  "about error sizes, not about stability)"
                  if worse_status == "unstable"
                  else f"the worse run is {worse_status or 'missing'}")
        return RatioOutcome([math.nan] * n, 0, 0, False, False, NOT_CONFIRMED,
                            reason)
    r = ratios(better, worse)
    with np.errstate(invalid="ignore"):
        smaller = int(np.sum(np.isfinite(r) & (r > 1.0)))
    in_range = int(np.sum(inside(r, lo, hi)))
    direction = smaller >= min_axes
    magnitude = direction and in_range >= min_axes
    missing = int(np.sum(~np.isfinite(r)))
    reason = f"{missing} axis value(s) missing" if missing else ""
    level = CONFIRMED if magnitude else DIRECTION if direction else NOT_CONFIRMED
    return RatioOutcome(r.tolist(), smaller, in_range, direction, magnitude,
                        level, reason)


def bound_claim(better, worse, bound, *, min_axes=None):
    """The outcome of "better's |value| is smaller than worse's, and at most
    `bound` (the thesis' absolute claim, e.g. "no delay": |lag| < 0.5 ms)"
    on one robot, per axis; three levels as ratio_claim: CONFIRMED when both
    hold on >= min_axes axes, DIRECTION when only the first does. An axis
    where either value is missing (NaN, None: e.g. a lag of a joint that does
    not move) is not measured; min_axes None needs every measured axis (and
    at least one). ratios: |worse| / |better| per axis (NaN where not
    measured)."""
    b, w = np.abs(_floats(better)), np.abs(_floats(worse))
    measured = np.isfinite(b) & np.isfinite(w)
    n_measured = int(np.sum(measured))
    need = n_measured if min_axes is None else min_axes
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(measured, w / b, np.nan)
    smaller = measured & (b < w)
    within = smaller & (b <= bound)
    direction = n_measured > 0 and int(smaller.sum()) >= max(need, 1)
    magnitude = direction and int(within.sum()) >= max(need, 1)
    missing = len(b) - n_measured
    reason = ("no axis measured" if n_measured == 0 else
              f"{missing} axis value(s) not measured" if missing else "")
    level = CONFIRMED if magnitude else DIRECTION if direction else NOT_CONFIRMED
    return RatioOutcome(r.tolist(), int(smaller.sum()), int(within.sum()),
                        bool(direction), bool(magnitude), level, reason)


# Remark 6 ("no delay"), one rule for every experiment: on every judged
# joint the claimant is not late (lag below NOT_LATE_MS; a lead is no delay)
# and the other source is (above LATE_MS). The station applies each command
# one control period after its sample: an observer that integrates its own
# tick's command leads an exact model's motion by that period, which this
# rule does not count against it.
NOT_LATE_MS = 0.5
LATE_MS = 1.0


def delay_claim(claimant_lag_ms, other_lag_ms, *, not_late_ms=NOT_LATE_MS,
                late_ms=LATE_MS):
    """The outcome of "the claimant has no delay, unlike the other" on one
    case, per joint (signed lags [ms], NaN where not judged: judged_lag):
    direction: the claimant less late than the other on every joint judged
    for both (at least one); magnitude: also the claimant < not_late_ms and
    the other > late_ms there. ratios: other − claimant [ms] per joint."""
    c, o = _floats(claimant_lag_ms), _floats(other_lag_ms)
    judged = np.isfinite(c) & np.isfinite(o)
    n = int(np.sum(judged))
    less_late = judged & (c < o)
    both = less_late & (c < not_late_ms) & (o > late_ms)
    direction = n > 0 and int(less_late.sum()) == n
    magnitude = direction and int(both.sum()) == n
    reason = "no joint judged" if n == 0 else ""
    level = CONFIRMED if magnitude else DIRECTION if direction else NOT_CONFIRMED
    return RatioOutcome(np.where(judged, o - c, np.nan).tolist(),
                        int(less_late.sum()), int(both.sum()), bool(direction),
                        bool(magnitude), level, reason)


def weakest(levels):
    """The weakest of three-level verdicts (a claim that must hold in every
    case holds as well as in its worst one); NOT_CONFIRMED for none."""
    levels = list(levels)
    if not levels:
        return NOT_CONFIRMED
    return max(levels, key=LEVELS.index)


def percentiles(samples):
    """Per axis (columns of samples: seeds x axes), the median, 5th and
    95th percentiles over the finite values (None for an axis without)."""
    samples = np.atleast_2d(np.asarray(samples, dtype=float))
    out = {"median": [], "p5": [], "p95": [], "n": []}
    for column in samples.T:
        finite = column[np.isfinite(column)]
        out["n"].append(int(finite.size))
        for key, q in (("median", 50), ("p5", 5), ("p95", 95)):
            out[key].append(float(np.percentile(finite, q)) if finite.size
                            else None)
    return out


def seed_verdict(outcomes, lo, hi, *, min_axes=6):
    """The statistics of a claim over seeds (one RatioOutcome each): a dict
    with n, the fractions and Wilson intervals of direction and magnitude,
    the per-axis ratio percentiles, and "verdict" (module doc)."""
    n = len(outcomes)
    k_direction = sum(o.direction for o in outcomes)
    k_magnitude = sum(o.magnitude for o in outcomes)
    stats = {"n": n, "range": [lo, hi], "min_axes": min_axes,
             "direction": {"k": k_direction,
                           "fraction": k_direction / n if n else None,
                           "wilson_95": list(wilson_interval(k_direction, n))},
             "magnitude": {"k": k_magnitude,
                           "fraction": k_magnitude / n if n else None,
                           "wilson_95": list(wilson_interval(k_magnitude, n))},
             "ratio": percentiles([o.ratios for o in outcomes]) if n else None,
             "diverged_worse": sum(o.reason == "the worse run diverged"
                                   for o in outcomes),
             "failed": sum(o.reason.startswith("the better run")
                           or o.reason.startswith("the worse run is")
                           for o in outcomes)}
    if n == 0:
        stats["verdict"] = NOT_CONFIRMED
    elif n == 1:
        stats["verdict"] = outcomes[0].level
    else:
        most = stats["direction"]["wilson_95"][0] > MOST
        medians = [math.nan if m is None else m for m in stats["ratio"]["median"]]
        typical = int(np.sum(inside(medians, lo, hi))) >= min_axes
        stats["verdict"] = (CONFIRMED if most and typical else
                            DIRECTION if most else NOT_CONFIRMED)
    return stats


def _g(value, digits=3):
    if value is None or math.isnan(value):
        return "–"
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    return f"{value:.{digits}g}"


def seed_text(stats, axes=None):
    """One line of a claim's seed statistics, for a report's table cell."""
    n = stats["n"]
    if not n:
        return "no seeds"
    lo, hi = stats["range"]
    d, m = stats["direction"], stats["magnitude"]
    parts = [f"{n} seeds: holds on {d['k']}/{n} = {d['fraction']:.2f} "
             f"[{d['wilson_95'][0]:.2f}, {d['wilson_95'][1]:.2f}]",
             f"inside {_g(lo)}–{_g(hi)}× on {m['k']}/{n} = {m['fraction']:.2f} "
             f"[{m['wilson_95'][0]:.2f}, {m['wilson_95'][1]:.2f}]"]
    ratio = stats["ratio"]
    names = axes or [f"axis {i + 1}" for i in range(len(ratio["median"]))]
    parts.append("ratio median (p5–p95) " + ", ".join(
        f"{name} {_g(med)} ({_g(p5)}–{_g(p95)})" for name, med, p5, p95 in
        zip(names, ratio["median"], ratio["p5"], ratio["p95"], strict=True)))
    if stats.get("diverged_worse"):
        parts.append(f"worse run diverged on {stats['diverged_worse']}")
    if stats.get("failed"):
        parts.append(f"a run failed on {stats['failed']}")
    return "; ".join(parts) + f" → {stats['verdict']}"


def outcome_text(outcome, lo, hi, *, min_axes=6):
    """One sentence on a single robot's outcome: the per-axis ratios, axes
    smaller and inside the range, the level in bold."""
    values = ", ".join(_g(r) for r in outcome.ratios)
    need = "every axis" if min_axes == len(outcome.ratios) else \
        f"≥ {min_axes}/{len(outcome.ratios)} axes"
    text = (f"ratios per axis {values}; smaller on {outcome.axes_smaller}/"
            f"{len(outcome.ratios)}, inside {_g(lo)}–{_g(hi)}× on "
            f"{outcome.axes_inside}/{len(outcome.ratios)} (needed: {need}) → "
            f"**{outcome.level}**")
    return text + (f" ({outcome.reason})" if outcome.reason else "")


# ---------------------------------------------------------------------------
# Comparison claims between the runs of an experiment.
# ---------------------------------------------------------------------------

@dc.dataclass
class Comparison:
    """A comparison claim between two runs of an experiment (by run label):
    `better`'s max errors are range[0]-range[1] times smaller than
    `worse`'s on >= min_axes axes. `source` says where the range is from."""
    id: str
    claim: str
    better: str
    worse: str
    range: tuple
    source: str
    min_axes: int = 6


def errors_and_status(metrics):
    """(max |e| per axis [mm x3, deg x3] with NaN where missing, status) of
    a run's metrics; (NaNs, None) for a run that is absent (metrics None)."""
    if metrics is None:
        return [math.nan] * 6, None
    position = metrics.get("max_abs_position_error_mm") or [None] * 3
    orientation = metrics.get("max_abs_orientation_error_deg") or [None] * 3
    return _floats(list(position) + list(orientation)).tolist(), metrics.get("status")


def comparison_outcome(comparison, metrics_by_label):
    """The RatioOutcome of a Comparison on one robot, from the metrics of
    its runs ({label: metrics dict}; a label absent = a missing run)."""
    better, better_status = errors_and_status(metrics_by_label.get(comparison.better))
    worse, worse_status = errors_and_status(metrics_by_label.get(comparison.worse))
    lo, hi = comparison.range
    return ratio_claim(better, worse, lo, hi, min_axes=comparison.min_axes,
                       better_status=better_status, worse_status=worse_status)


def comparison_entry(comparison, outcome):
    """The claims-list entry of a Comparison's single-robot outcome (for an
    experiment's results.json, read by reproduce.extract_claims)."""
    lo, hi = comparison.range
    finite = [r for r in outcome.ratios if math.isfinite(r)]
    simulated = (f"ratio {_g(min(finite))}–{_g(max(finite))}" if finite
                 else "ratio –")
    if any(math.isinf(r) for r in outcome.ratios):
        simulated = "ratio ∞ (the worse run diverged)"
    return {"id": comparison.id, "claim": comparison.claim,
            "thesis": f"ratio {_g(lo)}–{_g(hi)} ({comparison.source})",
            "simulation": (f"{simulated}; smaller on {outcome.axes_smaller}/"
                           f"{len(outcome.ratios)}, inside on "
                           f"{outcome.axes_inside}/{len(outcome.ratios)}"
                           + (f"; {outcome.reason}" if outcome.reason else "")),
            "verdict": outcome.level, "confirmed": outcome.confirmed,
            "range": [lo, hi], "min_axes": comparison.min_axes,
            "better": comparison.better, "worse": comparison.worse,
            "outcome": outcome.as_dict()}
