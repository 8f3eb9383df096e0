"""Bad input, one class at a time: each is refused with a Problem naming the file, the field, the
value and what is allowed, and through the real CLI with exit code 2 and no traceback."""

import math

import pytest

from dawr_mj.builders.experiment import build
from dawr_mj.errors import ScenarioError
from dawr_mj.sim.trace import GIB, memory_budget, trace_bytes
from dawr_mj.spec.documents import MAX_DEPTH, MAX_FILE_BYTES
from dawr_mj.spec.loading import load_scenario, validate_scenario
from tests.conftest import paper_document, pendulum_urdf, run_cli, shipped_document


def problems(doc, *, file="s.yaml", built=True):
    """The Problems of a document: from validation, and unless `built` is False from build."""
    with pytest.raises(ScenarioError) as info:
        scenario = validate_scenario(doc, file=file)
        if built:
            build(scenario)
    assert all(p.file == file for p in info.value.problems)
    return info.value.problems


def only(doc, **kw):
    (p,) = problems(doc, **kw)
    return p


def set_path(doc, path, value):
    """doc with the value at dotted `path` (list indices as numbers) replaced."""
    *parents, last = path.split(".")
    node = doc
    for part in parents:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value
    return doc


def force_document():
    return paper_document("paper_force")


# --- unknown keys, at any depth: inside lists and discriminated unions too -------------------

@pytest.mark.parametrize("make, parent, key, meant", [
    (paper_document, "", "duratoin", "duration"),
    (paper_document, "disturbances.0", "valu", "value"),
    (force_document, "plant.wall.end_effector", "radiuss", "radius"),
    (lambda: shipped_document("panda_wall"), "reference.moves.0", "too", "to"),
    (lambda: shipped_document("panda_push"), "disturbances.0", "forse", "force"),
    (lambda: shipped_document("ur5_payload"), "robot.payload", "mas", "mass"),
])
def test_a_misspelled_key_is_named_with_the_closest_valid_one(make, parent, key, meant):
    doc = make()
    node = doc
    for part in filter(None, parent.split(".")):
        node = node[int(part)] if isinstance(node, list) else node[part]
    node[key] = 1.0
    p = only(doc, built=False)
    assert p.field == f"{parent}.{key}".lstrip(".")
    assert f"did you mean '{meant}'" in p.allowed and "allowed:" in p.allowed


@pytest.mark.parametrize("key", ["str", "float", "list[float]", "joint_force"])
@pytest.mark.parametrize("parent", ["", "disturbances.0"])
def test_an_unknown_key_named_like_a_schema_type_is_still_named(parent, key):
    """pydantic names union members `str`, `float`, ... in its error locations; a user's key with
    such a name is the field all the same."""
    doc = paper_document()
    node = doc["disturbances"][0] if parent else doc
    node[key] = 1.0
    p = only(doc, built=False)
    assert p.field == f"{parent}.{key}".lstrip(".") and "unknown field" in p.allowed


def test_a_misspelled_compensator_parameter_is_named_in_its_list_entry():
    doc = paper_document()
    doc["compensators"] = ["none", {"name": "backcalc", "trackng_time": 0.1}]
    p = only(doc, built=False)
    assert p.field == "compensators.1.trackng_time" and "did you mean 'tracking_time'" in p.allowed
    assert str(p) == ("s.yaml: field 'compensators.1.trackng_time': got 0.1; unknown field "
                      "(did you mean 'tracking_time'?); allowed: name, tracking_time")


def test_every_problem_of_a_document_is_reported_once():
    doc = paper_document()
    doc["plant"]["timestepp"] = 1
    doc["disturbances"][0]["valu"] = 1
    doc["duration"] = "long"
    fields = [p.field for p in problems(doc, built=False)]
    assert sorted(fields) == ["disturbances.0.valu", "duration", "plant.timestepp"]


# --- wrong types, NaN and infinities, non-positive values -----------------------------------

@pytest.mark.parametrize("path, value", [
    ("plant.friction.coulomb", "lots"),
    ("reference.prefilter.a1", [1.0]),
    ("robot.initial_q", {"slider": 0.0}),
    ("plant.integrator", "verlet"),
    ("disturbances.0.start", None),
])
def test_a_wrong_type_is_named_with_its_value(path, value):
    p = only(set_path(paper_document(), path, value), built=False)
    assert p.field == path and p.value == value


@pytest.mark.parametrize("path, value", [
    ("plant.timestep", math.inf),
    ("disturbances.0.value", -math.inf),
    ("robot.initial_q", [math.nan]),
    ("plant.wall.stiffness", math.nan),
])
def test_nan_and_infinities_are_refused(path, value):
    p = only(set_path(force_document(), path, value), built=False)
    assert p.field.startswith(path) and "finite" in p.allowed


def test_yaml_spellings_of_nan_and_infinity_are_refused(write_scenario):
    text = (write_scenario(paper_document()).read_text()
            .replace("timestep: 0.001", "timestep: .inf").replace("value: 98.0", "value: .nan"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(write_scenario(text))
    assert {p.field for p in info.value.problems} == {"plant.timestep", "disturbances.0.value"}


@pytest.mark.parametrize("make, path, value", [
    (lambda: shipped_document("ur5_payload"), "robot.payload.mass", 0.0),
    (lambda: shipped_document("ur5_payload"), "robot.payload.radius", -0.06),
    (paper_document, "plant.timestep", 0.0),
    (force_document, "plant.wall.stiffness", -1000.0),
    (paper_document, "controller.gains.kp", 0.0),
    (paper_document, "model.mass_scale", 0.0),
    (paper_document, "controller.period", 0.0),
])
def test_non_positive_values_are_refused_where_only_positive_make_sense(make, path, value):
    p = only(set_path(make(), path, value), built=False)
    assert p.field == path and p.value == value and "greater than 0" in p.allowed


def test_a_negative_entry_of_a_per_joint_list_is_named_by_its_index():
    doc = shipped_document("panda_push")
    doc["robot"]["effort_limit"] = [87.0, 87.0, -87.0, 87.0, 12.0, 12.0, 12.0]
    p = only(doc, built=False)
    assert p.field == "robot.effort_limit.2" and p.value == -87.0


def test_a_per_joint_list_of_the_wrong_length_names_the_field_and_the_joint_count():
    doc = shipped_document("panda_push")
    doc["robot"]["initial_q"] = [0.0, 0.1]
    p = only(doc)
    assert p.field == "robot.initial_q" and "a list of 7" in p.allowed


@pytest.mark.parametrize("make, path, field", [
    (lambda: shipped_document("panda_push"), "controller.gains.wn", "controller.gains"),  # wn^3 = inf
    (lambda: shipped_document("ur5_payload"), "robot.payload.radius", "robot.payload"),  # m r^2 = inf
    (paper_document, "reference.prefilter.a1", "reference"),  # the prefilter's poles overflow
])
def test_numbers_whose_consequences_overflow_are_refused(make, path, field):
    p = only(set_path(make(), path, 1e300))
    assert p.field == field and "finite" in p.allowed


def test_a_move_too_short_for_floating_point_is_refused():
    doc = shipped_document("panda_wall")
    doc["reference"]["moves"][0]["duration"] = 1e-300  # 1 / duration^2 = inf
    p = only(doc)
    assert p.field == "reference" and "finite" in p.allowed


# --- control period --------------------------------------------------------------------------

def test_a_control_period_that_is_not_a_whole_number_of_steps_is_refused():
    doc = paper_document()
    doc["controller"]["period"] = 0.0025
    p = only(doc, built=False)
    assert p.field == "controller.period" and p.value == 0.0025
    assert p.allowed.startswith(
        "Control period should be an integer multiple of the physics step: got 0.0025 and 0.001")


def test_the_exact_discrete_task_form_needs_the_controller_on_every_step():
    doc = shipped_document("panda_force_wall")
    doc["controller"].setdefault("task", {})["discrete"] = True
    doc["controller"]["output"] = "task_pose"
    doc["controller"]["period"] = 2 * doc["plant"]["timestep"]
    p = only(doc, built=False)
    assert p.field == "controller.period" and "controller.task.discrete" in p.allowed


@pytest.mark.parametrize("period", [0.0005, 0.00099])
def test_a_control_period_shorter_than_the_plant_step_is_refused(period):
    doc = paper_document()
    doc["controller"]["period"] = period
    assert only(doc, built=False).field == "controller.period"


@pytest.mark.parametrize("period", [10.0, 12.0])
def test_a_control_period_at_or_beyond_the_duration_is_refused(period):
    """The controller would act once, at t = 0: every row alike but for one held u's clamp, and
    every J 0, which reads as a result."""
    doc = paper_document()  # duration 10 s, plant.timestep 1 ms
    doc["controller"]["period"] = period
    p = only(doc, built=False)
    assert (p.field, p.value) == ("controller.period", period)
    assert p.allowed.startswith(f"shorter than duration (10 s): with {period:g} s the controller acts"), p
    assert p.allowed.endswith(f"at most 9.999 s, or a duration of at least {period + 0.001:g} s"), p
    doc["controller"]["period"] = 9.999  # the longest period that fits: it acts twice
    assert build(validate_scenario(doc, file="s.yaml")).control_every == 9999


@pytest.mark.slow
def test_the_cli_refuses_a_control_period_as_long_as_the_run(tmp_path):
    proc = run_cli("run", "scenarios/paper_position.yaml", "--set", "controller.period=10.0",
                   "--out", str(tmp_path / "out"))
    assert proc.returncode == 2 and "Traceback" not in proc.stderr, proc.stderr
    (line,) = proc.stderr.splitlines()
    assert line.startswith("error: scenarios/paper_position.yaml: field 'controller.period': got 10.0; "
                           "shorter than duration (10 s)"), line
    assert not (tmp_path / "out").exists()


def test_whole_multiples_are_accepted_despite_rounding():
    doc = paper_document()
    doc["controller"]["period"] = 0.003  # 0.003 / 0.001 = 2.9999999999999996
    assert build(validate_scenario(doc, file="s.yaml")).control_every == 3


# --- robots, joints, links, URDFs and meshes -------------------------------------------------

def test_an_unknown_robot_lists_the_known_ones():
    doc = shipped_document("panda_push")
    doc["robot"]["name"] = "pandaa"
    p = only(doc)
    assert p.field == "robot.name" and p.value == "pandaa"
    assert "panda" in p.allowed and "ur5" in p.allowed and "slider" in p.allowed


def test_an_unknown_joint_of_an_arm_lists_its_joints():
    doc = shipped_document("panda_push")
    doc["disturbances"] = [{"joint": "panda_joint9", "value": 1.0, "start": 1.0, "end": 2.0}]
    p = only(doc)
    assert p.field == "disturbances.0.joint" and "panda_joint1" in p.allowed and "panda_joint7" in p.allowed
    assert "panda_finger_joint1" not in p.allowed  # locked: not a joint a force can act on


def test_an_unknown_link_lists_the_links():
    doc = shipped_document("panda_push")
    doc["disturbances"][0]["body"] = "panda_palm"
    p = only(doc)
    assert p.field == "disturbances.0.body" and p.value == "panda_palm" and "panda_hand" in p.allowed


def test_a_missing_urdf_is_named_with_where_it_was_looked_for(tmp_path):
    doc = paper_document()
    doc["robot"]["urdf"] = "arm.urdf"
    p = only(doc, file=str(tmp_path / "s.yaml"))
    assert p.field == "robot.urdf" and p.value == "arm.urdf" and str(tmp_path / "arm.urdf") in p.allowed


def _pendulum(tmp_path, mesh):
    (tmp_path / "pendulum.urdf").write_text(
        pendulum_urdf(rod=f'<visual><geometry><mesh filename="{mesh}"/></geometry></visual>')
    )
    return {
        "name": "pendulum", "duration": 0.1,
        "robot": {"urdf": "pendulum.urdf"},
        "plant": {"timestep": 0.001, "friction": {"law": "none"}},
        "controller": {"gains": {"level": "frequency", "wn": 10.0}},
        "reference": {"step": 0.1},
    }


@pytest.mark.parametrize("mesh", ["meshes/rod.stl", "package://pendulum_description/meshes/rod.stl",
                                  "file:///nonexistent/rod.stl"])
def test_a_missing_mesh_is_a_warning_naming_the_file_the_link_and_the_uri(tmp_path, mesh, capsys):
    """The plant reads no meshes: a missing one only leaves the recording without it."""
    exp = build(validate_scenario(_pendulum(tmp_path, mesh), file=str(tmp_path / "s.yaml")))
    assert exp.model.joint_names == ["hinge"]
    (missing,) = [m for m in exp.meshes if m.path is None]
    assert (missing.link, missing.uri) == ("rod", mesh)
    (line,) = capsys.readouterr().err.splitlines()
    urdf = tmp_path / "pendulum.urdf"
    assert line.startswith(f"warning: {urdf}: link 'rod': mesh '{mesh}' not found (looked for ")
    build(validate_scenario(_pendulum(tmp_path, mesh), file=str(tmp_path / "s.yaml")))
    assert capsys.readouterr().err == ""  # once per process: a sweep builds the robot once per run


def test_mesh_dirs_must_exist(tmp_path):
    doc = _pendulum(tmp_path, "meshes/rod.stl")
    (tmp_path / "assets").mkdir()
    doc["robot"]["mesh_dirs"] = ["assets", "elsewhere"]
    p = only(doc, file=str(tmp_path / "s.yaml"))
    assert p.field == "robot.mesh_dirs.1" and p.value == "elsewhere"
    assert p.allowed == f"an existing folder (looked for {tmp_path / 'elsewhere'})"


def test_a_mesh_that_exists_is_accepted(tmp_path):
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "rod.stl").write_bytes(b"solid rod\nendsolid rod\n")
    exp = build(validate_scenario(_pendulum(tmp_path, "meshes/rod.stl"), file=str(tmp_path / "s.yaml")))
    assert exp.model.joint_names == ["hinge"]


# --- gains -----------------------------------------------------------------------------------

def test_gains_breaking_assumption_2_on_one_joint_of_an_arm_name_that_joint():
    doc = shipped_document("panda_push")
    ki = [1000.0] * 7
    ki[2] = 5000.0  # kd kp = 2000 < ki: matrix (17) has a pole in the right half plane
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 100.0, "kd": 20.0, "ki": ki}
    p = only(doc)
    assert p.field == "controller.gains" and "output 'panda_joint3' breaks Assumption 2" in p.allowed


def test_assumption_1_needs_positive_kp_and_kd_which_the_schema_asks_for():
    # [[0, 1], [-kp, -kd]] is Hurwitz iff kp, kd > 0: a zero gain is caught as a field
    doc = paper_document()
    doc["controller"]["gains"] = {"level": "acceleration", "kp": 100.0, "kd": 0.0, "ki": 10.0}
    p = only(doc)
    assert p.field == "controller.gains.kd" and "greater than 0" in p.allowed


# --- time windows ----------------------------------------------------------------------------

def test_a_window_ending_before_it_starts_names_its_end():
    doc = paper_document()
    doc["disturbances"][0]["end"] = 0.5
    p = only(doc, built=False)
    assert p.field == "disturbances.0.end" and "after start" in p.allowed


def test_force_control_without_a_wall_names_the_output():
    doc = force_document()
    del doc["plant"]["wall"]
    p = only(doc, built=False)
    assert p.field == "controller.output" and "plant.wall" in p.allowed


def test_task_settings_that_need_no_robot_are_refused_at_validation():
    doc = shipped_document("panda_push")
    doc["controller"]["task"] = {"posture": {"kp": 4.0}}
    p = only(doc, built=False)
    assert (p.field, p.value) == ("controller.task", {"body": None, "point": None, "posture": {
        "kp": 4.0, "kd": 10.0, "q": None}, "discrete": False})
    assert p.allowed == ("nothing here: controller.task belongs to the task-space outputs (task_pose, "
                         "task_force), and controller.output is 'position'")

    doc = shipped_document("panda_force_wall")
    del doc["plant"]["wall"]
    doc.pop("expect")
    p = only(doc, built=False)
    assert (p.field, p.value) == ("plant.wall", None)
    assert p.allowed == "a wall to press on: controller.output 'task_force' needs one"

    doc = shipped_document("panda_force_wall")
    doc["controller"]["task"]["discrete"] = True
    p = only(doc, built=False)
    assert (p.field, p.value) == ("controller.task.discrete", True)
    assert p.allowed == ("false for 'task_force' (the exact discrete form needs an output computed from "
                         "q, and the force is measured); it is for 'task_pose'")


@pytest.mark.parametrize("task, refused", [
    ({"body": "panda_link3"}, True),
    ({"point": [0.0, 0.0, 0.2]}, True),
    ({"body": "panda_hand"}, False),  # the sphere's own body and centre, spelled out
    ({"point": [0.0, 0.0, 0.1 + 1e-9]}, False),
])
def test_the_task_force_point_is_the_contact_sphere(task, refused):
    doc = shipped_document("panda_force_wall")
    assert doc["plant"]["wall"]["end_effector"] == {"body": "panda_hand", "point": [0.0, 0.0, 0.1],
                                                    "radius": 0.02}
    doc["controller"]["task"].update(task)
    if not refused:
        validate_scenario(doc, file="s.yaml")
        return
    p = only(doc, built=False)
    assert p.field == "controller.task"
    assert p.allowed == ("for 'task_force' the controlled point is the wall's contact sphere "
                         "(panda_hand at [0.0, 0.0, 0.1]): leave body and point out")


def test_build_checks_a_scenario_that_was_not_validated():
    """A `Scenario` made without `validate_scenario` gets the same Problems from `build`."""
    from dawr_mj.spec.schema import Scenario

    doc = force_document()
    del doc["plant"]["wall"]
    with pytest.raises(ScenarioError) as info:
        build(Scenario.model_validate({**doc, "source": "s.yaml"}))
    (p,) = info.value.problems
    assert (p.file, p.field) == ("s.yaml", "controller.output") and "plant.wall" in p.allowed


def test_the_release_time_defaults_to_the_end_of_the_last_disturbance():
    doc = paper_document()
    assert validate_scenario(doc).release_time == doc["disturbances"][0]["end"]
    assert validate_scenario(set_path(paper_document(), "metrics.release_time", 2.5)).release_time == 2.5
    assert validate_scenario({**paper_document(), "disturbances": []}).release_time is None


def test_overlapping_moves_name_the_moves():
    doc = shipped_document("panda_wall")
    doc["reference"]["moves"][1]["start"] = 1.0
    p = only(doc, built=False)
    assert p.field == "reference.moves" and "move 1 starts at 1.0 s" in p.allowed


# --- durations and sizes beyond memory -------------------------------------------------------

def test_a_run_needing_more_memory_than_the_budget_is_refused_before_allocating():
    doc = shipped_document("panda_push")
    doc["duration"] = 1.0e6  # 1e9 steps x 3 rows x 7 joints
    p = only(doc)
    assert p.field == "duration" and p.value == 1.0e6
    assert "GiB" in p.allowed and "1e+09 steps x 3 rows x 7 joints" in p.allowed
    assert "shorten the duration (at most" in p.allowed and "plant.timestep" in p.allowed


def test_a_step_count_beyond_floating_point_is_refused_as_memory():
    doc = paper_document()
    doc["plant"]["timestep"] = 1e-300
    doc["duration"] = 1e300  # inf steps: no OverflowError, no numpy error
    for d in doc["disturbances"]:
        d["end"] = 5.0
    p = only(doc)
    assert p.field == "duration" and "inf steps" in p.allowed


def test_more_compensators_than_the_scenario_lists_are_checked_too():
    """`compare` runs every law: the budget holds for the rows simulated, not only those listed."""
    from dawr_mj.builders.rows import simulate
    from dawr_mj.compensators import COMPENSATORS

    doc = paper_document()
    per_step = trace_bytes(1, 1, 1, 1)
    # fits 3 rows (none, daw, twin) but not 6 (every law and the twin)
    doc["duration"] = memory_budget() / (4.5 * per_step) * doc["plant"]["timestep"]
    exp = build(validate_scenario(doc, file="s.yaml"))
    with pytest.raises(ScenarioError) as info:
        simulate(exp, list(COMPENSATORS))
    (p,) = info.value.problems
    assert p.field == "duration" and f"x {len(COMPENSATORS) + 1} rows" in p.allowed


def test_the_budget_is_at_most_8_gib():
    assert 0 < memory_budget() <= 8 * GIB


def test_a_run_shorter_than_two_steps_is_refused():
    doc = paper_document()
    doc["duration"] = 0.0012  # 1.2 steps: one step
    doc["disturbances"] = []
    p = only(doc, built=False)
    assert p.field == "duration"
    assert p.allowed == "at least two plant steps: >= 0.002 s at plant.timestep 0.001 s"


# --- files: huge, binary, nested, duplicate keys, tags ---------------------------------------

def _load_text(write_scenario, text, name="s.yaml"):
    path = write_scenario(text, name)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    (p,) = info.value.problems
    assert p.file == str(path)
    return p


def test_a_huge_file_is_refused_before_it_is_read(write_scenario):
    p = _load_text(write_scenario, "# " + "x" * MAX_FILE_BYTES + "\n")
    assert "bytes" in p.value and f"under {MAX_FILE_BYTES} bytes" in p.allowed


BINARY = [b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR", b"name: a\x00b\n", b"\xff\xfe\x00n"]


@pytest.mark.parametrize("data", BINARY)
def test_a_binary_file_is_refused(tmp_path, data):
    path = tmp_path / "s.yaml"
    path.write_bytes(data)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    (p,) = info.value.problems
    assert p.value == "binary data" and "UTF-8" in p.allowed


def test_deep_nesting_is_refused_without_exhausting_the_stack(write_scenario):
    p = _load_text(write_scenario, "name: " + "[" * 200_000 + "]" * 200_000 + "\n")
    assert f"nesting deeper than {MAX_DEPTH} levels" in p.allowed and p.value.startswith("line 1")


def test_a_duplicate_key_is_refused_with_its_line(write_scenario):
    p = _load_text(write_scenario, "name: a\nduration: 1.0\nname: b\n")
    assert p.value == "line 3, column 1" and "duplicate key 'name'" in p.allowed


def test_a_folder_is_not_a_scenario(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(tmp_path)
    assert str(info.value) == f"{tmp_path}: a folder, not a scenario file"


def test_a_device_is_not_read():
    """A pipe or a device may block or never end: only regular files are opened."""
    with pytest.raises(ScenarioError) as info:
        load_scenario("/dev/zero")
    assert str(info.value) == "/dev/zero: a character device, not a regular file"


def test_set_values_are_parsed_as_safely_as_files():
    with pytest.raises(ScenarioError) as info:
        validate_scenario(paper_document(), file="s.yaml", overrides=["plant.timestep=" + "[" * 100])
    (p,) = info.value.problems
    assert p.field == "plant.timestep" and "nesting deeper" in p.allowed
    with pytest.raises(ScenarioError, match="Python tags"):
        validate_scenario(paper_document(), file="s.yaml", overrides=["name=!!python/name:os.system"])


# --- through the real command line -----------------------------------------------------------

@pytest.mark.slow
def test_each_class_of_bad_input_exits_2_naming_file_and_field(write_scenario, tmp_path):
    """One `dawr-mj check` over many bad files: all are reported together, none is run."""
    cases = {}

    def case(name, doc, field):
        doc.setdefault("expect", {"none": {"overshoot": {"min": 0.0}}})
        cases[write_scenario(doc, f"{name}.yaml")] = field

    case("unknown_key", set_path(paper_document(), "disturbances.0.valu", 1.0), "disturbances.0.valu")
    case("wrong_type", set_path(paper_document(), "plant.friction.viscous", "much"), "plant.friction.viscous")
    case("negative", set_path(paper_document(), "robot.effort_limit", -1.0), "robot.effort_limit")
    case("period", set_path(paper_document(), "controller.period", 0.0015), "controller.period")
    case("robot", set_path(shipped_document("panda_push"), "robot.name", "optimus"), "robot.name")
    case("window", set_path(paper_document(), "disturbances.0.end", 11.0), "disturbances.0.end")
    case("memory", set_path(shipped_document("bench_panda"), "duration", 1e7), "duration")
    gains = {"level": "acceleration", "kp": 1.0, "kd": 1.0, "ki": 9.0}
    case("gains", set_path(paper_document(), "controller.gains", gains), "controller.gains")
    mesh = _pendulum(tmp_path, "meshes/missing.stl")
    mesh["robot"].update(urdf=str(tmp_path / "pendulum.urdf"), mesh_dirs=["no_such_folder"])
    case("mesh_dirs", mesh, "robot.mesh_dirs.0")
    (tmp_path / "binary.yaml").write_bytes(b"\x00\x01\x02")
    cases[tmp_path / "binary.yaml"] = ""

    proc = run_cli("check", *map(str, cases))
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""
    lines = proc.stderr.removeprefix("error: ").splitlines()
    for path, field in cases.items():
        (line,) = [line for line in lines if line.startswith(f"{path}: ")]
        assert f"field '{field or '(document)'}': got " in line


@pytest.mark.slow
def test_run_refuses_an_output_folder_that_is_a_file_before_running(tmp_path):
    target = tmp_path / "taken"
    target.write_text("not a folder")
    for out in (target, target / "sub"):
        proc = run_cli("run", "scenarios/paper_position.yaml", "--out", str(out), "--no-rerun")
        assert proc.returncode == 2 and "Traceback" not in proc.stderr
        assert f"output folder {out}" in proc.stderr and "choose another --out" in proc.stderr
        assert proc.stdout == ""  # refused before the run: no table
    assert target.read_text() == "not a folder"


def test_argparse_errors_exit_2_without_a_traceback():
    proc = run_cli("run", "--no-such-option")
    assert proc.returncode == 2 and "usage:" in proc.stderr and "Traceback" not in proc.stderr
