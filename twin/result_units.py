"""The units of a result file's numbers, named once: a ``units`` block built from the keys a result holds.

Every number in ``results.json`` (and the other JSON results) sits under a key that says what it is: a
contract signal (``hand_unit_x`` [m], ``foup_acc_y`` [m/s^2], ``moving_mass_stroke_x`` [m]), a quantity with
its unit in its name (``wall_s``, ``peak_um``, ``f_hz``) or a ratio (``reduction``, ``nrmse``). The block maps
each such key that occurs in the result to its unit, so a reader need not guess; a key that names neither is
not listed (:func:`unnamed` finds them, and the tests hold the shipped results to having none).

The block maps key names, not paths: a contract signal ("foup_acc_x") is listed with its signal's unit, the
unit of its peaks (``runs.<run>.foup_acc_x``); where the same name sits under a key the block lists as a
reduction (``reductions.foup_acc_x``), the number is that reduction.
"""
from __future__ import annotations

import re

REDUCTION = "1 - closed/open of a peak (0.25: 25 % smaller, -0.6: 60 % larger)"
REDUCTION_GOAL = "1 - closed/open of a peak, the goal"
FLOOR = "1 (largest |nudged/open - 1| of the open loop's peak under the nudges)"
FLOOR_UP = "1 (largest nudged/open - 1 of the open loop's peak under the nudges, >= 0)"
BEYOND_FLOOR = "closed/max(open, nudged open) - 1 of the signal's peak (> 0: larger)"
WORST_BEYOND_FLOOR = "closed/max(open, nudged open) - 1 of the signal's peak, the largest (> 0: larger)"
#: units of keys that say what of a contract signal the numbers under them are (``reductions.foup_acc_x`` is a
#: reduction, not an acceleration)
OF_A_SIGNAL = {REDUCTION, FLOOR, FLOOR_UP, BEYOND_FLOOR, WORST_BEYOND_FLOOR}

#: whole keys with a unit of their own
EXACT: dict[str, str] = {
    "peak": "the signal's own unit (m or m/s^2)", "peaks": "the signal's own unit (m or m/s^2)",
    "open_loop_peak": "the signal's own unit (m or m/s^2)", "closed_loop_peak": "the signal's own unit (m or m/s^2)",
    "rms_error_axes": "the reference's unit (m/s^2; m for the displacement ILC)",
    "num": "polynomial coefficients, highest power first (s or z)",
    "den": "polynomial coefficients, highest power first (s or z)",
    "b": "polynomial coefficients, highest power first (s or z)",
    "a": "polynomial coefficients, highest power first (s or z)",
    "sos": "second-order sections (b0 b1 b2 a0 a1 a2)",
    "zero_factors": "[1, c1 (rad/s), c0 (rad^2/s^2)] of s^2 + c1 s + c0",
    "pole_factors": "[1, c1 (rad/s), c0 (rad^2/s^2)] of s^2 + c1 s + c0",
    "dt": "s", "timestep": "s", "duration": "s", "f": "Hz", "q": "rad/s",
    "target_amplitude": "m", "settle_tol": "1 (relative)", "blocks_taken_over": "count",
    "lowest_error_iteration": "count", "trend_mps2_per_s": "m/s^2 per s",
    "parameters": "each parameter's own SI unit (kg, N/m, N s/m)",
    "level": "1 (factor on the friction law's force)", "reductions": REDUCTION, "score": REDUCTION + ", the worst over signals",
    "tuning_score": REDUCTION + ", the worst over signals",
    "share_of_possible_reduction": "1 ((open - run) / (open - bound) of the peak)",
    "gain": "the fitted TF's gain (tf_units)",
    "max_abs_pole": "1 (|z| of the largest closed-loop pole)", "min_zeta": "1 (a damping ratio)",
    "bode_integral": "1 ((1/pi) of the integral of ln|det S| over 0-pi rad per sample)",
    "unstable_log_sum": "1 (sum of ln|z| over the open loop's poles outside the unit circle)",
    "sos_vs_exact": "1 (largest relative error of the frequency response)",
    "direct_form_vs_exact": "1 (largest relative error of the frequency response)",
    "vs_continuous": "1 (largest relative error of the frequency response)",
    "q_vs_continuous": "1 (largest relative error of the frequency response)",
    "harm": "closed/open - 1 of the worst signal's peak (> 0: larger than open loop)",
    "worst_harm": "closed/open - 1 of the worst signal's peak (> 0: larger than open loop)",
    "harm_bound": "1 (the largest closed/open - 1 of a peak allowed)", "floor": FLOOR, "floor_up": FLOOR_UP,
    "nudged_max": "the signal's own unit (m or m/s^2)",
    "beyond_floor": BEYOND_FLOOR, "worst_beyond_floor": WORST_BEYOND_FLOOR,
    "harm_beyond_floor": "closed/max(open, nudged open) - 1 of the worst signal's peak (> 0: larger)",
    "worst_harm_beyond_floor": "closed/max(open, nudged open) - 1 of the worst signal's peak (> 0: larger)",
    "goal": REDUCTION_GOAL, "theta": "the cancellation filter's coefficients (controllers.shaped_dobc)",
    "worst_untrained": REDUCTION, "judged": REDUCTION + ", where the key below names no other unit",
    "thesis_table_4_1": "rows of (frequency [rad/s], theoretical lag [deg], measured lag [deg])",
}

#: the contract's signals (twin.metrics): hand-unit displacement, FOUP acceleration, magnet stroke
SIGNALS: tuple[tuple[re.Pattern, str], ...] = (
    (re.compile(r"(hand_unit|x_hu|x1)(_[xy])?(_peak)?"), "m"),
    (re.compile(r"(foup_acc|acc_foup|a_foup|acc_hu|a_hu)(_[xy])?(_peak)?"), "m/s^2"),
    (re.compile(r"moving_mass_stroke(_peak)?(_[xy])?"), "m"),
)

#: a key's last word (statistics stripped) that is a unit
UNIT_WORDS: dict[str, str] = {
    "m": "m", "um": "um", "mm": "mm", "s": "s", "ms": "ms", "us": "us", "hz": "Hz", "mps2": "m/s^2",
    "mps": "m/s", "a": "A", "n": "N", "ns": "N s", "kg": "kg", "deg": "deg", "rad": "rad", "db": "dB",
    "pct": "%", "v": "V", "npm": "N/m", "nspm": "N s/m",
}

#: last words that end in a compound unit
COMPOUND: dict[tuple[str, ...], str] = {
    ("rad", "s"): "rad/s", ("n", "per", "a"): "N/A", ("a", "per", "m"): "A/m", ("ns", "per", "m"): "N s/m",
    ("n", "per", "m"): "N/m", ("1", "per", "s2"): "1/s^2", ("m", "per", "a"): "m/A", ("n", "kg"): "N kg",
    ("mps2", "per", "a"): "m/s^2 per A", ("per", "min"): "1/min", ("per", "s2"): "1/s^2", ("m", "rthz"): "m/sqrt(Hz)",
}

#: words that make a key a statistic of what precedes them
STAT_WORDS = {"sum", "mean", "max", "min", "rms", "total", "worst", "median", "p5", "p10", "p25", "p50", "p75",
              "p90", "p95"}

#: words that make a key a ratio (checked after the units: ``gain_to_m_per_a_db`` is in dB)
RATIO_WORDS = {"ratio", "over", "share", "fraction", "nrmse", "correlation", "efficiency", "coverage", "relative",
               "zeta", "spread", "gain", "factor", "factors", "score", "error", "tol", "tolerance", "restitution",
               "crest", "shares", "margin"}

#: words that make a key a count or an index
COUNT_WORDS = {"hits", "count", "samples", "draws", "iteration", "iterations", "seed", "seeds", "index", "order",
               "rank", "points", "sections", "steps", "size", "threads", "workers", "missed", "kept", "blocks",
               "periods", "states", "draw", "frequencies", "diverged", "n", "inputs", "variables", "shape", "references",
               "meeting", "sizes", "nudges", "impacts"}

GAIN_WORDS = {"kp": "A/m", "ki": "A/(m s)", "kd": "A s/m"}



def unit_of(key: str) -> str | None:
    """The unit of a result's ``key``, read off its name, or None when its name says nothing."""
    k = key.lower()
    if k in EXACT:
        return EXACT[k]
    if ":" in k:  # a Monte Carlo parameter ("body_mass:foup"): its draw
        return "1 (factor of the nominal value)"
    for pattern, unit in SIGNALS:
        if pattern.fullmatch(k):
            return unit
    words = k.split("_")
    if "reduction" in words or "reductions" in words:
        return REDUCTION
    if len(words) > 2 and words[-1] in ("x", "y"):  # "current_hf_rms_a_x": per axis
        words = words[:-1]
    if words[0] in ("nrmse", "correlation") or "nrmse" in words:
        return "1 (a ratio)"
    if "vs" in words[1:]:  # "rms_db_vs_thesis": the unit sits before what it is compared with
        words = words[:words.index("vs", 1)]
    if len(words) > 2 and words[-2:] == ["per", "axis"]:
        words = words[:-2]
    while len(words) > 1 and words[-1] in STAT_WORDS and words[-2] != "per":
        words = words[:-1]
    for tail, unit in COMPOUND.items():
        if tuple(words[-len(tail):]) == tail and len(words) > len(tail) - (tail[0] == "per"):
            return unit
    if len(words) > 1 and words[-1] in UNIT_WORDS:
        return UNIT_WORDS[words[-1]]
    if len(words) > 2 and words[1] == "per" and words[0] in UNIT_WORDS:  # "us_per_sim_sample"
        return UNIT_WORDS[words[0]]
    if words[0] in GAIN_WORDS or (len(words) > 1 and words[1] in GAIN_WORDS):
        return GAIN_WORDS[words[0] if words[0] in GAIN_WORDS else words[1]]
    if RATIO_WORDS & set(words):
        return "1 (a ratio)"
    if words[-1] in ("seed", "seeds") and words[0] != "n":  # a seed names a draw; it counts nothing
        return "an integer (a seed)"
    if COUNT_WORDS & set(words) or words[0] in ("n", "of", "points"):
        return "count"
    return None


def _walk(obj, ancestors: tuple[str, ...], block: dict[str, str], missing: set[str]) -> None:
    """Every number of ``obj`` (nested dicts and lists) gets the unit of its own key or, where that names none
    (an axis, a statistic, a run's or a file's name), of the nearest key above it that does (counts skipped: a
    count does not give its items a unit). That key goes into ``block``; a number no key names goes, by its own
    key, into ``missing``."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            k = str(k)
            if _holds_number(v):
                found = _resolve(k, ancestors)
                if found is None:
                    missing.add(k)
                else:
                    block[found[0]] = found[1]
            _walk(v, (*ancestors, k), block, missing)
    elif isinstance(obj, (list, tuple)):
        for v in obj:
            _walk(v, (*ancestors, _LIST), block, missing)


_LIST = "[]"  # marks, among a number's ancestors, where its path went through a list


def _resolve(key: str, ancestors: tuple[str, ...]) -> tuple[str, str] | None:
    """(key, unit) of the nearest of ``key`` and its ancestors that names a unit; a count above a list (the
    ``iterations`` a list of records sits under) gives the records' numbers no unit. A contract signal's name
    ("foup_acc_x") says which signal, not what of it: under a key that names a reduction
    (``reductions.foup_acc_x``) or another ratio of the signal's peak (:data:`OF_A_SIGNAL`) the number is that."""
    through_list, found = False, None
    for k in (key, *reversed(ancestors)):
        if k == _LIST:
            through_list = True
            continue
        unit = unit_of(k)
        if unit is None or (unit == "count" and through_list):
            continue
        if found is None:
            found = (k, unit)
            if not _is_signal(k):
                return found
        elif unit in OF_A_SIGNAL:
            return k, unit
    return found


def _is_signal(key: str) -> bool:
    return any(pattern.fullmatch(key.lower()) for pattern, _ in SIGNALS)


def _holds_number(v) -> bool:
    if isinstance(v, bool):
        return False
    if isinstance(v, (int, float)):
        return True
    if isinstance(v, (list, tuple)):
        return any(_holds_number(x) for x in v)
    return False


def units_block(result: dict) -> dict[str, str]:
    """``{key: unit}`` for every key of ``result`` that gives one of its numbers its unit, sorted."""
    block: dict[str, str] = {}
    _walk(result, (), block, set())
    return dict(sorted(block.items()))


def unnamed(result: dict) -> list[str]:
    """Keys of ``result`` holding a number that neither they nor a key above them give a unit (what a reader
    would have to guess)."""
    missing: set[str] = set()
    _walk(result, (), {}, missing)
    return sorted(missing)


def with_units(result: dict) -> dict:
    """``result`` with its ``units`` block first (a result's own ``units`` entry is replaced)."""
    body = {k: v for k, v in result.items() if k != "units"}
    return {"units": units_block(body), **body}
