"""dawr_mj.build: the output registry, each output's start y0, and the layers around build."""

from types import SimpleNamespace
from typing import get_args

import numpy as np
import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.builders.laws import loop_facts, make_compensator
from dawr_mj.builders.output import OUTPUTS
from dawr_mj.spec.loading import validate_scenario
from dawr_mj.spec.schema import ControllerSpec
from tests.conftest import paper_document, shipped_document


def test_every_output_the_schema_allows_has_a_builder():
    assert set(OUTPUTS) == set(get_args(ControllerSpec.model_fields["output"].annotation))


@pytest.mark.parametrize("make, kind", [
    (paper_document, "position"),
    (lambda: paper_document("paper_force"), "force"),
    (lambda: shipped_document("panda_force_wall"), "task_force"),
])
def test_the_reference_starts_at_the_outputs_value_at_q0(make, kind):
    doc = make()
    doc.pop("expect", None)
    exp = build(validate_scenario(doc))
    assert exp.scenario.controller.output == kind
    y0 = exp.reference.sample(np.array([0.0]))[0][0]
    if kind == "position":
        np.testing.assert_array_equal(y0, exp.q0)
    elif kind == "force":  # the force reference starts from no contact
        np.testing.assert_array_equal(y0, [0.0])
    else:
        np.testing.assert_array_equal(y0, exp.output.initial(exp.q0))


def test_a_task_pose_starts_at_its_value_at_q0():
    doc = shipped_document("panda_push")
    doc.pop("expect", None)
    doc["controller"].update(output="task_pose", gains={"level": "frequency", "wn": 10.0})
    doc["reference"] = {"kind": "prefiltered_step", "step": 0.01}
    exp = build(validate_scenario(doc))
    assert exp.output.names == ["x", "y", "z", "rx", "ry", "rz"]
    np.testing.assert_array_equal(exp.reference.sample(np.array([0.0]))[0][0], exp.output.initial(exp.q0))


def test_the_compensator_factory_reads_only_what_it_names():
    """`make_compensator` takes any object with the `LoopSource` attributes, not only an Experiment."""
    exp = build(validate_scenario(paper_document()))
    source = SimpleNamespace(scenario=exp.scenario, model=exp.model, output=exp.output, gains=exp.gains,
                             q0=exp.q0, plant=SimpleNamespace(effort_limit=exp.plant.effort_limit),
                             control_period=exp.control_period)
    facts, expected = loop_facts(source), loop_facts(exp)
    np.testing.assert_array_equal(facts.accel_to_force, expected.accel_to_force)
    clamp = make_compensator(source, "clamp", 2)
    assert clamp.limit.tolist() == make_compensator(exp, "clamp", 2).limit.tolist()


