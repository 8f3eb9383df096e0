"""`dawr-mj bench`: the closed loop's cost per step against the compiled floor, in one process.

The floor is the least the loop cannot avoid per row and plant step: one `mujoco.mj_step` and one
Pinocchio `rnea` (the computed torque), on the same model. It is each workload's own plant,
compiled with `compile_plant(exp.plant, saturated=True)` (with a wall, its contact included) and
stepped from the experiment's `q0`; the computed torque `rnea(q, qd, 0)` is written to `ctrl`, and
with a wall a constant push of `WALL_PUSH` newtons into it (`J(q0)^T f`) keeps the contact closed.

Timing is interleaved: after one warm-up call of each, the floor and the loop under test take
turns (floor, single, floor, batch, floor, single, ...), `repeats` rounds, and medians are taken;
the ratios are between medians of one run of this command, so that they hold while the load of
this shared machine changes (absolute times mean little).

Each entry of `workloads` (`joint`: `scenarios/bench_panda.yaml`, the 7-DOF Panda; `wall_force`:
`scenarios/paper_force.yaml`, the paper's 1-DOF slider pressing its wall at 0.1 ms; `task_force`:
`scenarios/panda_force_wall.yaml`, the Panda pressing a wall in task space) holds, for the first
`steps` plant steps of its scenario:

- `floor_us`: the floor per plant-step;
- `single_ratio`: one saturated DAW row and its unsaturated twin (two plant-steps per time
  step), time per plant-step / floor; `single_step_ratio` is the same per time step;
- `batch_ratio`: a batch of `batch` rows (`batch - 1` DAW rows and the twin), time per run-step
  / floor;
- the times in us, `targets` (`single_ratio` <= 2.5, `batch_ratio` <= 1.5, each with `met`),
  the `overrides` applied to its scenario (`WORKLOAD_OVERRIDES`) and the DAW row's
  `saturated_fraction` in the timed window.

The top-level `floor_us`, `single_ratio`, `batch_ratio` and their times are the `joint` workload's.
`scaling` is the cost by joint count and batch size (each arm against its own floor),
`mujoco_batch` MuJoCo's `mujoco.batch.Batch` against a per-row `mj_step` loop (`mujoco_stepping`),
`recording` the recording's cost in process, `sweeps` the throughput of whole sweeps with one
simulation per point and with points as rows of one (`sweep_throughput`), `end_to_end` wall times
of whole commands in fresh processes, `stages` where the time of one `run` goes (imports,
read, build, simulation, metrics, each file written, the interpreter), for paper_position and
panda_push. The plain one-row loop is not timed here (no
`reference_ratio`): it is a test oracle (`tests/oracle_loop.py`), not a loop the package runs.

The loop under test is `dawr_mj.sim.loop.run_rows`, the one every command runs.

A module per benchmark: `floor` (the floor and its wall push), `workloads`, `scaling`, `mujoco_batch`,
`recording`, `sweeps`, `end_to_end` (the imports, the runs and the compare ratio, in one interleaved
schedule) and `stages`; `common` holds what they share (the scenarios, `Sizes`, `interleaved_medians`,
the targets' verdicts) and `report` puts the sections together (`report`, `format_report`). The command
that checks its arguments and prints the report is `dawr_mj.runners.commands.bench`.
"""
