"""The findings of the sweep studies README quotes, as Markdown made from the sweeps' tables.

`STUDIES` lists (block name, make, inputs): `make(context)` reads `context.sweep(NAME)` (the
results table of `scenarios/sweeps/NAME.yaml`, run or resumed into `runs/NAME`) or runs a
shipped scenario (`context.outcome`) and returns the block's text; `inputs` are the files it is
made from, which the block's stamp hashes (`dawr_mj.runners.numbers.blocks`). Every number is read from the
tables; the sentences around them are fixed, so a finding that stops holding reads wrong
rather than silently: where a sentence's claim depends on the numbers (which law is smaller),
the code picks the words.
"""

from __future__ import annotations

import math

import numpy as np

from dawr_mj.runners.numbers.runs import number

POSITION = "scenarios/paper_position.yaml"
PANDA = "scenarios/panda_push.yaml"
LAWS = ("daw", "conditional", "backcalc", "clamp")


def _spec(name: str) -> str:
    return f"scenarios/sweeps/{name}.yaml"


def _rows(context, name: str) -> list[dict]:
    return context.sweep(name).to_pylist()


def _at(rows: list[dict], law: str, **axes) -> dict:
    """The row of `law` at the point whose axis values are `axes` (dotted names with `__`)."""
    keys = {key.replace("__", "."): value for key, value in axes.items()}
    for row in rows:
        if row["compensator"] == law and all(
            math.isclose(row[k], v, rel_tol=1e-9, abs_tol=1e-12) for k, v in keys.items()
        ):
            return row
    raise LookupError(f"no {law} row at {keys}")


def _law(rows: list[dict], law: str) -> list[dict]:
    return [row for row in rows if row["compensator"] == law]


def _span(values) -> str:
    values = np.asarray(list(values), dtype=float)
    return f"{number(float(values.min()), 2)}-{number(float(values.max()), 2)}"


def _quantiles(values: np.ndarray) -> str:
    """The 10th and 90th percentiles of `values`, as `A-B`."""
    return f"{number(float(np.percentile(values, 10)), 2)}-{number(float(np.percentile(values, 90)), 2)}"


def _points(rows: list[dict]) -> list[dict[str, dict]]:
    """The table's rows grouped by point, in the table's order: one {compensator: row} each."""
    by_point: dict[str, dict[str, dict]] = {}
    for row in rows:
        by_point.setdefault(row["point_id"], {})[row["compensator"]] = row
    return list(by_point.values())


def _pct(fraction: float) -> str:
    return f"{100 * fraction:.3g} %"


# -- model uncertainty (sec. 5.1) ---------------------------------------------------------------


def friction_table(context) -> str:
    """The plant's Coulomb friction against the model's 25 N (`uncertainty_position_wide`), at
    -50 .. +200 %, then the findings of the +-50 % grid, the random plants and the wide grid."""
    wide = _rows(context, "uncertainty_position_wide")
    lines = [
        "| plant f_c vs model | overshoot none / daw [m] | IAE none / daw | J none / daw |",
        "|---|---|---|---|",
    ]
    for pct in (-50, 0, 50, 100, 150, 200):
        none, daw = (
            _at(wide, law, plant__friction__coulomb=25.0 * (1 + pct / 100)) for law in ("none", "daw")
        )
        cells = [
            f"{number(none[m], 2 if m == 'J' else 3)} / {number(daw[m], 2 if m == 'J' else 3)}"
            for m in ("overshoot", "iae", "J")
        ]
        level = f"{pct:+d} %" if pct else "0 %"
        lines.append(f"| {level} | " + " | ".join(cells) + " |")
    narrow = _rows(context, "uncertainty_position") + _rows(context, "uncertainty_position_random")
    pairs = [
        (n, d) for n in _law(narrow, "none") for d in _law(narrow, "daw") if n["point_id"] == d["point_id"]
    ]
    j_share = max(d["J"] / n["J"] for n, d in pairs)
    lines += [
        "",
        f"- Within +-50 % ({len(pairs)} plants: the 11-point grid and 32 random plants with both "
        f"f_c and sigma_2 within +-50 %): overshoot {_span(d['overshoot'] for _, d in pairs)} m with DAW "
        f"against {_span(n['overshoot'] for n, _ in pairs)} m without; `J(daw)` at most "
        f"{_pct(j_share)} of `J(none)`.",
    ]
    levels = sorted({row["plant.friction.coulomb"] for row in wide})

    def first_above(metric: str) -> float | None:
        for fc in levels:
            if (
                fc > 25.0
                and _at(wide, "none", plant__friction__coulomb=fc)[metric]
                <= _at(wide, "daw", plant__friction__coulomb=fc)[metric]
            ):
                return fc
        return None

    def pct(fc: float) -> str:
        return f"{100 * (fc / 25.0 - 1):+.0f} %"

    iae_fc, over_fc = first_above("iae"), first_above("overshoot")
    j_below = [
        fc
        for fc in levels
        if fc > 25.0
        and _at(wide, "none", plant__friction__coulomb=fc)["J"]
        < _at(wide, "daw", plant__friction__coulomb=fc)["J"]
    ]
    matched = _at(wide, "none", plant__friction__coulomb=25.0)
    if over_fc is not None:
        at = _at(wide, "none", plant__friction__coulomb=over_fc)
        lines.append(
            f"- With more friction in the plant than in the model (10 % steps): the plain loop saturates "
            f"{_pct(at['saturated_fraction'])} of the run at {pct(over_fc)} against "
            f"{_pct(matched['saturated_fraction'])} at 0 %, its peak \\|x_c\\| is "
            f"{number(at['peak_abs_xc'], 2)} against {number(matched['peak_abs_xc'], 2)}."
        )
    lines.append(
        f"- The plain loop's IAE is at or below DAW's from {pct(iae_fc) if iae_fc else 'no level'}, its "
        f"overshoot from {pct(over_fc) if over_fc else 'no level'} "
        f"(DAW stops helping at about {over_fc / 25.0:.2g} times the compensated Coulomb friction)"
        if over_fc
        else "- DAW's overshoot stays below the plain loop's at every level up to +200 %"
    )
    lines[-1] += (
        "; `J` of the plain loop is below DAW's at "
        + (", ".join(pct(fc) for fc in j_below) if j_below else "no level")
        + "."
    )
    none0, daw0 = (_at(wide, law, plant__friction__coulomb=0.0) for law in ("none", "daw"))
    lines.append(
        f"- At -100 % (no Coulomb friction in the plant) condition (11) "
        f"{'holds' if none0['condition_11'] else 'fails'}: the plain loop overshoots "
        f"{number(none0['overshoot'], 2)} m, DAW {number(daw0['overshoot'], 2)} m."
    )
    return "\n".join(lines)


def _with_and_without(rows: list[dict]) -> str:
    """"Overshoot A-B m with DAW against C-D m without" over every point of a 5.1 sweep."""
    spans = [_span(r["overshoot"] for r in _law(rows, law)) for law in ("daw", "none")]
    return f"Overshoot {spans[0]} m with DAW against {spans[1]} m without compensation"


def mass_findings(context) -> str:
    """The model's mass scaled 2.0 .. 0.667 (`uncertainty_mass`)."""
    rows = _rows(context, "uncertainty_mass")
    baselines = [r["overshoot"] for law in ("conditional", "backcalc", "clamp") for r in _law(rows, law)]
    largest = max(r["J"] for r in _law(rows, "daw"))
    return (f"{_with_and_without(rows)}; `J(daw)` at most {number(largest, 2)} "
            f"(against {_span(r['J'] for r in _law(rows, 'none'))}); the three baselines' overshoot "
            f"{_span(baselines)} m.")


def lugre_findings(context) -> str:
    """The LuGre plant, its Coulomb level -50 .. +50 % (`uncertainty_lugre`)."""
    rows = _rows(context, "uncertainty_lugre")
    matched = _at(rows, "daw", plant__friction__coulomb=25.0)["J"]
    largest = max(r["J"] for r in _law(rows, "daw"))
    return (f"{_with_and_without(rows)}; `J(daw)` {number(matched, 2)} at the matched Coulomb level and at "
            f"most {number(largest, 2)}, against {_span(r['J'] for r in _law(rows, 'none'))} for `none`.")


def panda_uncertainty_findings(context) -> str:
    """The Panda push with the model's mass and the plant's friction off (`uncertainty_panda_push`)."""
    rows = _rows(context, "uncertainty_panda_push")
    none, daw = _law(rows, "none"), _law(rows, "daw")
    key = "overshoot.panda_joint6"
    text = (
        f"Joint 6, the one that saturates, overshoots {_span(r[key] for r in none)} rad without "
        f"compensation and {_span(r[key] for r in daw)} rad with DAW over the {len(none)} points."
    )
    worse = []
    for n in none:
        d = next(r for r in daw if r["point_id"] == n["point_id"])
        for j in range(1, 8):
            k = f"overshoot.panda_joint{j}"
            if d[k] > n[k] + 0.01:  # 10 mrad: below it, the two are the same swing
                worse.append(
                    f"joint {j} at mass scale {n['model.mass_scale']:g}, friction "
                    f"{n['plant.friction.coulomb']:g} N m ({number(d[k], 2)} against {number(n[k], 2)} rad)"
                )
    return text + (
        " DAW overshoots more than the uncompensated arm (by over 10 mrad) on " + "; ".join(worse) + "."
        if worse
        else " DAW never overshoots more than the uncompensated arm by over 10 mrad."
    )


# -- the over-range study -------------------------------------------------------------------------


def study_position_findings(context) -> str:
    """Condition (11) on the 10,000 points of `study_position`."""
    rows = _rows(context, "study_position")
    points = _points(rows)
    ok = sum(all(r["status"] == "ok" for r in p.values()) for p in points)
    held = [p for p in points if p["none"]["condition_11"]]
    free = [p for p in points if not p["none"]["condition_11"]]

    def ratios(group):
        return np.array(
            [p["daw"]["overshoot"] / p["none"]["overshoot"] for p in group if p["none"]["overshoot"] > 0]
        )

    def smaller(group, metric):
        return np.mean([p["daw"][metric] < p["none"][metric] for p in group])

    r_held, r_free = ratios(held), ratios(free)
    paper = next(
        p
        for p in points
        if math.isclose(p["none"]["plant.friction.coulomb"], 25.0)
        and math.isclose(p["none"]["robot.effort_limit"], 100.0)
        and math.isclose(p["none"]["model.mass_scale"], 1.0)
    )
    worse = [p for p in held if p["daw"]["overshoot"] >= p["none"]["overshoot"]]
    where = sorted({(p["none"]["plant.friction.coulomb"], p["none"]["robot.effort_limit"]) for p in worse})
    saturating = [p for p in free if p["none"]["saturated_fraction"] > 0]
    lines = [
        f"- {len(points):,} points ({len(rows):,} rows), {ok:,} with every row `ok`. Condition (11) "
        f"(98 N + f_c > u_max: dotted) holds at {len(held):,} points. There DAW's overshoot is a median "
        f"{number(float(np.median(r_held)), 2)} of none's (10-90 %: {_quantiles(r_held)}) and smaller at "
        f"{_pct(smaller(held, 'overshoot'))} of "
        f"them; its deviation from the twin is smaller at {_pct(smaller(held, 'tracking_deviation'))}.",
        f"- The paper's point (f_c 25 N, u_max 100 N, mass matched): {number(paper['daw']['overshoot'])} m "
        f"against {number(paper['none']['overshoot'])} m.",
    ]
    if worse:
        shown = "; ".join(f"f_c = {fc:g} N and u_max = {u:g} N" for fc, u in where[:3])
        lines.append(
            f"- Where (11) holds DAW overshoots at least as much as none at {len(worse)} points ({shown}"
            f"{', ...' if len(where) > 3 else ''}): none {_span(p['none']['overshoot'] for p in worse)} m, "
            f"DAW {_span(p['daw']['overshoot'] for p in worse)} m."
        )
    lines.append(
        f"- Where (11) fails ({len(free):,} points) DAW's overshoot is a median "
        f"{np.median(r_free):.2f} of none's (at most {r_free.max():.2f}, "
        f"above 1.05 at {_pct(float(np.mean(r_free > 1.05)))}); at the {len(saturating):,} of them where the "
        f"plain loop still saturates, DAW's deviation from the twin is smaller at "
        f"{_pct(smaller(saturating, 'tracking_deviation'))}."
    )
    return "\n".join(lines)


def study_panda_findings(context) -> str:
    """Condition (11) on the Panda push (`study_panda_push`)."""
    rows = _rows(context, "study_panda_push")
    points = _points(rows)
    held = [p for p in points if p["none"]["condition_11"]]
    top = max(p["none"]["robot.effort_scale"] for p in held)
    key = "overshoot.panda_joint6"
    ratio = [
        (p["daw"][key] / p["none"][key], p["none"]["robot.effort_scale"]) for p in held if p["none"][key] > 0
    ]
    worst = max(ratio)
    above = [p for p in points if p["none"]["robot.effort_scale"] > top + 1e-9]
    gap = max((abs(p["daw"][key] - p["none"][key]) for p in above), default=0.0)
    same = (
        "the two are the same to the bit" if gap == 0 else f"the two differ by at most {number(gap, 2)} rad"
    )
    return (
        f"(11) holds up to {top:.3g} x the limits ({len(held)} of {len(points)} points); there DAW's joint-6 "
        f"overshoot is a median {number(float(np.median([r for r, _ in ratio])), 2)} of none's, and at most "
        f"{number(worst[0], 2)} x none's (at {worst[1]:.3g} x the limits). Above {top:.3g} x, {same}."
    )


# -- the robustness study -------------------------------------------------------------------------

ROBUSTNESS_ROWS = (
    ("5.1, exact sensors and drives", "robustness_position_delay", {"sensing__delay": 0}),
    ("5.1, noise 1e-4 m", "robustness_position_noise", {"sensing__position_noise": 1e-4}),
    ("5.1, noise 1e-3 m", "robustness_position_noise", {"sensing__position_noise": 1e-3}),
    ("5.1, delay 25 ms", "robustness_position_delay", {"sensing__delay": 25}),
    ("5.1, rate limit 1000 N/s", "robustness_position_rate", {"actuation__rate_limit": 1000.0}),
    ("5.1, rate limit 300 N/s", "robustness_position_rate", {"actuation__rate_limit": 300.0}),
    ("5.1, bandwidth 5 Hz", "robustness_position_bandwidth", {"actuation__bandwidth_hz": 5.0}),
    ("Panda, exact sensors and drives", "robustness_panda_delay", {"sensing__delay": 0}),
    ("Panda, noise 1e-3 rad", "robustness_panda_noise", {"sensing__position_noise": 1e-3}),
    ("Panda, delay 25 ms", "robustness_panda_delay", {"sensing__delay": 25}),
    ("Panda, rate limit 1000 N m/s", "robustness_panda_rate", {"actuation__rate_limit": 1000.0}),
    ("Panda, rate limit 300 N m/s", "robustness_panda_rate", {"actuation__rate_limit": 300.0}),
    ("Panda, bandwidth 5 Hz", "robustness_panda_bandwidth", {"actuation__bandwidth_hz": 5.0}),
)
ROBUSTNESS_SPECS = tuple(dict.fromkeys(name for _, name, _ in ROBUSTNESS_ROWS))


def robustness_table(context) -> str:
    """Each effect at one level: the two-sided peak error after release (the overshoot in
    brackets) of every law and the twin; in bold the best of the four laws where it is not DAW,
    and DAW where it is the worst of them."""
    lines = [
        "| effect | none | daw | conditional | backcalc | clamp | twin |",
        "|---|---|---|---|---|---|---|",
    ]
    for title, name, axes in ROBUSTNESS_ROWS:
        rows = _rows(context, name)
        suffix = ".panda_joint6" if name.startswith("robustness_panda") else ""
        got = {law: _at(rows, law, **axes) for law in ("none", *LAWS, "unsaturated")}
        peak = {law: row[f"peak_error_after_release{suffix}"] for law, row in got.items()}
        ok = {law: row["status"] == "ok" for law, row in got.items()}
        laws = [law for law in LAWS if ok[law]]
        best = min(laws, key=peak.get) if laws else None
        worst = max(laws, key=peak.get) if laws else None
        cells = []
        for law in ("none", *LAWS, "unsaturated"):
            if not ok[law]:
                cells.append("div.")
                continue
            text = number(peak[law])
            if (law == best and law != "daw") or (law == "daw" == worst):
                text = f"**{text}**"
            if law != "unsaturated":
                text += f" ({number(got[law][f'overshoot{suffix}'])})"
            cells.append(text)
        lines.append(f"| {title} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def robustness_j(context) -> str:
    """The robustness sweeps' points where `J(daw)` is not the smallest of the five laws' J (over
    the rows that did not diverge), as a list; one line saying so where there are none."""
    found = []
    for name in ROBUSTNESS_SPECS:
        rows = _rows(context, name)
        suffix = ".panda_joint6" if name.startswith("robustness_panda") else ""
        axis = next(key for key in rows[0] if key.startswith(("sensing.", "actuation.")))
        for point in dict.fromkeys(row["point_id"] for row in rows):
            got = {row["compensator"]: row for row in rows if row["point_id"] == point}
            j = {
                law: got[law][f"J{suffix}"]
                for law in ("none", *LAWS)
                if got[law]["status"] == "ok" and math.isfinite(got[law][f"J{suffix}"])
            }
            if "daw" not in j:
                continue
            best = min(j, key=j.get)
            if best != "daw":
                found.append(
                    f"- `{name}` at `{axis}={got['daw'][axis]:g}`: {best} {number(j[best], 2)} "
                    f"against DAW's {number(j['daw'], 2)}"
                )
    return "\n".join(found) if found else "- nowhere: `J(daw)` is the smallest at every level."


# -- the combined effects: panda_push_real_arm -----------------------------------------------------

SEEDS = range(10)
LISTS = (
    ("daw",),
    ("none", "daw"),
    ("none", "daw", "conditional"),
    ("none", "daw", "conditional", "backcalc", "clamp"),
    ("none", "daw", "conditional", "backcalc", "clamp", "mraw"),
)
"""The compensator lists DAW's row is run beside (its numbers must not depend on them)."""


def real_arm_findings(context) -> str:
    """`panda_push_real_arm` over 10 noise seeds (joint 6's two-sided peak error and J per law,
    the twin's swing), the uncompensated arm on its stops, and DAW's joint-6 peak error beside
    each compensator list of `LISTS`."""
    runs = [context.outcome("panda_push_real_arm", None, (f"sensing.seed={seed}",)) for seed in SEEDS]
    k = runs[0].output_names.index("panda_joint6")
    laws = list(runs[0].result.traces)

    def spread(label: str, metric: str, digits: int = 3) -> str:
        values = [float(run.metrics[label][metric][k]) for run in runs]
        return f"{number(min(values), digits)}-{number(max(values), digits)}"

    stops = [float(v) for v in runs[0].metrics["none"]["time_at_joint_limit"]]
    beside = [
        float(
            context.outcome("panda_push_real_arm", chosen, ()).metrics["daw"]["peak_error_after_release"][k]
        )
        for chosen in LISTS
    ]
    lines = [
        f"- Over {len(SEEDS)} noise seeds (`sensing.seed` 0-{len(SEEDS) - 1}), joint 6's two-sided peak "
        "error "
        "after release [rad]: "
        + ", ".join(f"{law} {spread(law, 'peak_error_after_release')}" for law in laws)
        + f"; the twin's {spread('unsaturated', 'peak_error_after_release')}.",
        "- Joint 6's `J` over the same seeds: "
        + ", ".join(f"{law} {spread(law, 'J')}" for law in laws)
        + ".",
        f"- With seed 0 (the scenario's), without compensation every joint spends "
        f"{number(min(stops), 2)}-{number(max(stops), 2)} s on a stop"
        + ("" if all(v > 0 for v in stops) else " (not every joint reaches one)")
        + f"; with DAW the longest is {number(float(max(runs[0].metrics['daw']['time_at_joint_limit'])), 2)}"
        " s.",
        "- With seed 0, DAW's joint-6 peak error is "
        + (
            f"{beside[0]:.6f} rad beside each of the {len(LISTS)} compensator lists tried (DAW alone, with "
            "none, "
            "with conditional, the five laws, all six), the same to the bit."
            if len(set(beside)) == 1
            else "; ".join(f"{v:.6f} rad beside {', '.join(c)}" for v, c in zip(beside, LISTS, strict=True))
            + "."
        ),
    ]
    return "\n".join(lines)


STUDIES = [
    (
        "uncertainty_friction",
        friction_table,
        (
            _spec("uncertainty_position_wide"),
            _spec("uncertainty_position"),
            _spec("uncertainty_position_random"),
            POSITION,
        ),
    ),
    ("uncertainty_mass", mass_findings, (_spec("uncertainty_mass"), POSITION)),
    ("uncertainty_lugre", lugre_findings, (_spec("uncertainty_lugre"), POSITION)),
    ("uncertainty_panda", panda_uncertainty_findings, (_spec("uncertainty_panda_push"), PANDA)),
    ("study_position", study_position_findings, (_spec("study_position"), POSITION)),
    ("study_panda", study_panda_findings, (_spec("study_panda_push"), PANDA)),
    ("robustness", robustness_table, (*(_spec(name) for name in ROBUSTNESS_SPECS), POSITION, PANDA)),
    ("robustness_j", robustness_j, (*(_spec(name) for name in ROBUSTNESS_SPECS), POSITION, PANDA)),
    ("real_arm_seeds", real_arm_findings, ("scenarios/panda_push_real_arm.yaml",)),
]
