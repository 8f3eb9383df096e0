"""A finished scenario: its experiment, its traces and its metrics, and the `metrics.json` it makes.

Below both `run` (which makes outcomes) and `recording`, `expectations` (which read them).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from dawr_mj.analysis.metrics import METRICS, Judging, undefined_metrics
from dawr_mj.analysis.runaway import Runaway, runaways
from dawr_mj.analysis.sensitivity import HEADLINE, PERTURBATION, SENSITIVE_CHANGE, Sensitivity
from dawr_mj.artifacts import json_ready
from dawr_mj.conventions import TWIN
from dawr_mj.sim.experiment import Experiment
from dawr_mj.sim.trace import RunResult, Trace


@dataclass
class ScenarioOutcome:
    """A finished scenario (`run_scenario`): its traces and its metrics per compensator.

    `result`: the `RunResult` (`.traces[law]`, `.twin`: `Trace` arrays over time).
    `metrics[label][metric]`: an array (m,), one value per output in `output_names` order, for
    every saturated row's label and for the twin under "unsaturated"; metric names are `METRICS`,
    units per output in `experiment.output.units` and `metrics.METRIC_UNITS`; time metrics are
    NaN for "never". `metrics_document()` is the same as the `metrics.json` dict.
    """

    experiment: Experiment
    result: RunResult
    metrics: dict[str, dict[str, np.ndarray]]
    judging: Judging
    """The release, overshoot side, settling band and effort limits every row was judged by."""
    sensitivity: Sensitivity | None = None
    """How far each row's metrics move under a tiny perturbation of the initial state
    (`dawr_mj.analysis.sensitivity`); None when not measured."""

    @property
    def output_names(self) -> list[str]:
        return list(self.experiment.output.names)

    def trace(self, label: str) -> Trace:
        """The row `label`'s trace: a compensator's, or the twin's under "unsaturated"."""
        return self.result.twin if label == TWIN else self.result.traces[label]

    def undefined(self, label: str) -> dict[str, str]:
        """{metric: why} for the row's metrics that are undefined because a run ended early
        (`metrics.undefined_metrics`); NaN in `metrics`, null in metrics.json."""
        return undefined_metrics(self.trace(label), self.result.twin)

    def diverged(self) -> dict[str, str]:
        """{label: "diverged at t = T s: REASON"} for every row (the twin too) that diverged."""
        return {label: trace.ended for label, trace in self._runs().items() if trace.status == "diverged"}

    def failed(self) -> dict[str, str]:
        """{label: REASON} for every row whose law failed (`dawr_mj.sim.law_calls`: it raised or
        gave back what is not x_c); the reason names the law, the call, the step and the time."""
        return {label: trace.reason for label, trace in self._runs().items() if trace.status == "failed"}

    def runaways(self, label: str) -> list[Runaway]:
        """The joints of row `label` that ran away (`dawr_mj.analysis.runaway`: more than a turn
        from q0, or past their URDF range by more than a stop lets through), in joint order."""
        model = self.experiment.model
        return runaways(self.trace(label).q, self.experiment.q0, self.judging.joint_range,
                        list(model.joint_names), list(model.joint_units))

    def flags(self) -> dict[str, dict[str, list[str]]]:
        """{label: {joint: [FLAG, ...]}} for every row (the twin too) with a joint that ran away."""
        found = {label: {r.joint: r.flags for r in self.runaways(label)} for label in self.metrics}
        return {label: joints for label, joints in found.items() if joints}

    def _runs(self) -> dict[str, Trace]:
        """Every row's trace by label, the twin's under "unsaturated"."""
        return {label: self.trace(label) for label in self.metrics}

    def metrics_document(self) -> dict:
        """The `metrics.json` contract: {"scenario", "compensators": {COMP: {METRIC: VALUE}}}; every
        row has its "status" ("ok", "diverged", "failed"), and one that ended early "diverged_at"
        or "failed_at" [s] and its "reason", and its "flags": {JOINT: [FLAG, ...]}, the joints that
        ran away (`dawr_mj.analysis.runaway`; {} for none); a row whose metrics are undefined because a run
        ended early has them null and says why under "undefined": {METRIC: REASON}.

        With the sensitivity measured (`dawr_mj.analysis.sensitivity`), every row also carries
        "sensitivity": {METRIC: CHANGE} (the relative change of each metric under the perturbed
        initial state, per output as the metrics are; null for an infinite change: a time that
        is "never" in one run only) and "sensitive": true when a headline metric moves by more
        than 1 %; and the document carries "sensitivity": {"perturbation" (of each joint's
        range), "delta" (q0' - q0 per joint [rad or m]), "sensitive_change", "headline",
        "sensitive_rows"}. Without it, none of these keys."""
        names = self.output_names

        def shape(values: np.ndarray):
            if len(names) == 1:
                return float(values[0])
            return {name: float(v) for name, v in zip(names, values, strict=True)}

        compensators = {}
        for comp, metrics in self.metrics.items():
            entry = {metric: shape(metrics[metric]) for metric in METRICS}
            trace = self.trace(comp)
            entry["status"] = trace.status
            entry.update(trace.ending_fields())
            entry["flags"] = {r.joint: r.flags for r in self.runaways(comp)}
            undefined = self.undefined(comp)
            if undefined:
                entry["undefined"] = undefined
            if self.sensitivity is not None:
                change = self.sensitivity.change[comp]
                entry["sensitivity"] = {metric: shape(change[metric]) for metric in METRICS}
                entry["sensitive"] = self.sensitivity.sensitive(comp)
            compensators[comp] = entry
        unsat = compensators.pop(TWIN)
        document = {
            "scenario": self.experiment.scenario.name,
            "outputs": names,
            "units": dict(zip(names, self.experiment.output.units, strict=True)),
            "overshoot_side": {name: int(s) for name, s in zip(names, self.judging.side, strict=True)},
            "settling_band": {name: float(b) for name, b in zip(names, self.judging.band, strict=True)},
            "release_time": self.result.release_time,
            "compensators": compensators,
            "unsaturated": unsat,
        }
        if self.sensitivity is not None:
            joints = self.experiment.model.joint_names
            document["sensitivity"] = {
                "perturbation": PERTURBATION,
                "delta": {name: float(v) for name, v in zip(joints, self.sensitivity.delta, strict=True)},
                "sensitive_change": SENSITIVE_CHANGE,
                "headline": list(HEADLINE),
                "sensitive_rows": self.sensitivity.sensitive_rows(),
            }
        return document

    def sensitive_rows(self) -> list[str]:
        """The labels of the rows whose headline metrics move by more than 1 % under the
        perturbation (`dawr_mj.analysis.sensitivity`); empty when it was not measured."""
        return [] if self.sensitivity is None else self.sensitivity.sensitive_rows()

    def metrics_dict(self) -> dict:
        """`metrics_document()` as plain JSON values (NaN and infinities as None): equal to
        `json.load` of the run's metrics.json."""
        return json_ready(self.metrics_document())

    def metrics_frame(self):
        """The metrics as a pandas DataFrame: one row per (row label, output), in run order (the
        compensators, then "unsaturated"), columns `row`, `output`, `status` ("ok", "diverged", "failed")
        and one float64 column per metric of `metrics.METRICS` (NaN where undefined; units as in
        metrics.json). Needs pandas (`pip install 'dawr_mj[pandas]'`)."""
        from dawr_mj.sim.tables import require_pandas

        pd = require_pandas()
        names = self.output_names
        runs = {**self.result.traces, TWIN: self.result.twin}
        records = [
            {"row": label, "output": name, "status": runs[label].status,
             **{metric: float(values[metric][j]) for metric in METRICS}}
            for label, values in self.metrics.items()
            for j, name in enumerate(names)
        ]
        return pd.DataFrame.from_records(records, columns=["row", "output", "status", *METRICS])

    def to_pandas(self):
        """The traces in long form (`dawr_mj.sim.tables.traces_long`) as a pandas DataFrame: columns
        time [s], row, output, signal (categoricals) and value. Needs pandas
        (`pip install 'dawr_mj[pandas]'`)."""
        from dawr_mj.sim.tables import long_frame

        return long_frame(self.result)
