# ---
# jupyter:
#   jupytext:
#     formats: py:percent,ipynb
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # The paper's section 5, reproduced
#
# Yoon, Yamada, Park and Yoon, *Dynamic Anti-Windup for Robot Systems with Friction*, section 5:
# a 1-DOF slider (M = 6.67 kg, Coulomb friction 25 N, viscous 48.54 N s/m, |u| <= 100 N) is
# pushed by a 98 N disturbance that, with friction, exceeds the actuator's limit (condition 11).
#
# - **5.1 position** (`scenarios/paper_position.yaml`): a 0.1 m step, the push on [1, 4) s.
#   Figure 2 without compensation, figure 3 with the proposed dynamic anti-windup (DAW, eq. 18).
# - **5.2 force** (`scenarios/paper_force.yaml`): a 50 N step against a 1000 N/m wall, the push
#   on [1, 6) s. Figure 4 without compensation, figure 5 with DAW.
#
# Each figure shows the output against the reference (dotted, as in the paper), the controller
# state x_c beside the unsaturated twin's (the loop run without a limit, which DAW reproduces:
# Theorem 1), and the commanded u with the applied sat(u) (u is a band where the slider sticks:
# the controller's Coulomb term f_c sgn(qd) flips with the sign of a velocity near zero). The
# last table compares the six compensators of the harness on both experiments.
#
# Both scenarios run at their full length and step (5.2 at 0.1 ms: 100 000 plant steps, 6 rows
# in one batch); nothing is shortened, and the notebook takes about 25 s end to end here, the
# kernel's start included.
# This file is `examples/paper.py` (jupytext percent format); `examples/paper.ipynb` is
# generated from it with `jupytext --to ipynb examples/paper.py`.

# %%
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

import dawr_mj
from dawr_mj import COMPENSATORS, load_scenario, run_scenario


def repository_root(start: Path) -> Path:
    """The checkout holding `scenarios/`: `start` or the first of its parents that has it."""
    for folder in (start, *start.parents):
        if (folder / "scenarios" / "paper_position.yaml").is_file():
            return folder
    raise FileNotFoundError(f"no scenarios/paper_position.yaml in {start} or above: open it in a checkout")


SCENARIOS = repository_root(Path.cwd()) / "scenarios"
LAWS = list(COMPENSATORS)  # every built-in law, in rank order: none, daw, conditional, ...
print(f"dawr_mj {dawr_mj.__version__}; compensators: {', '.join(LAWS)}")

# %% [markdown]
# ## Running both experiments
#
# `run_scenario` simulates every saturated row and the unsaturated twin in one batch and computes
# the metrics. `outcome.result.traces[law]` holds the arrays over time (`t` (n,) [s]; `y`, `y_d`,
# `x_c` (n, m); `u`, `sat_u` (n, nv)), `outcome.result.twin` the twin's, and
# `outcome.metrics[law][metric]` one value per output.

# %%
position = run_scenario(load_scenario(SCENARIOS / "paper_position.yaml"), compensators=LAWS)
force = run_scenario(load_scenario(SCENARIOS / "paper_force.yaml"), compensators=LAWS)
for outcome in (position, force):
    result = outcome.result
    print(f"{outcome.experiment.scenario.name}: {result.twin.t.size} samples at {result.timestep:g} s, "
          f"rows {', '.join([*result.traces, 'unsaturated'])}")


# %%
def paper_figure(outcome, law: str, title: str):
    """Output vs reference, x_c vs the twin's, and u, sat(u) of one law: the paper's Figs. 2-5."""
    result, unit = outcome.result, outcome.experiment.output.units[0]
    trace, twin = result.traces[law], result.twin
    limit = float(outcome.experiment.plant.effort_limit[0])
    fig, (y_ax, xc_ax, u_ax) = plt.subplots(3, 1, sharex=True, figsize=(7.5, 7.5), layout="constrained")
    y_ax.plot(trace.t, trace.y_d[:, 0], "k:", linewidth=1.4, label="reference $y_d$")
    y_ax.plot(trace.t, trace.y[:, 0], color="C0", linewidth=1.5, label=f"output $y$ ({law})")
    y_ax.plot(twin.t, twin.y[:, 0], color="0.55", linestyle="--", linewidth=1.0, label="unsaturated twin")
    xc_ax.plot(trace.t, trace.x_c[:, 0], color="C1", linewidth=1.5, label=f"$x_c$ ({law})")
    xc_ax.plot(twin.t, twin.x_c[:, 0], color="0.55", linestyle="--", linewidth=1.0, label="$x_c$ of the twin")
    u_ax.plot(trace.t, trace.u[:, 0], color="C2", linewidth=0.9, alpha=0.7, label="commanded $u$")
    u_ax.plot(trace.t, trace.sat_u[:, 0], color="C3", linewidth=1.4, label="applied sat($u$)")
    for sign in (1.0, -1.0):
        u_ax.axhline(sign * limit, color="0.3", linewidth=0.8, linestyle="-.")
    for ax in (y_ax, xc_ax, u_ax):
        for d in outcome.experiment.scenario.disturbances:
            ax.axvspan(d.start, d.end, color="tab:red", alpha=0.08, linewidth=0)
        ax.grid(True, linewidth=0.4, alpha=0.6)
        ax.legend(loc="best", fontsize=8)
    y_ax.set_ylabel(f"$y$ [{unit}]")
    xc_ax.set_ylabel(f"$x_c$ [{unit} s]")
    u_ax.set_ylabel("force [N]")
    u_ax.set_xlabel("t [s]  (shaded: the 98 N disturbance)")
    y_ax.set_title(title)
    plt.show()


def overshoot_line(outcome, law: str) -> str:
    metrics, unit = outcome.metrics[law], outcome.experiment.output.units[0]
    return (f"{law}: overshoot {metrics['overshoot'][0]:.4g} {unit}, "
            f"peak |x_c| {metrics['peak_abs_xc'][0]:.4g} {unit} s, J {metrics['J'][0]:.3g}")


# %% [markdown]
# ## Figure 2: position control without compensation
#
# While the actuator saturates (1-4 s) the integrator state x_c grows linearly, far from the
# twin's; after the push ends the output overshoots the 0.1 m reference by about 0.24 m.

# %%
paper_figure(position, "none", "Fig. 2: position control without compensation (5.1)")
print(overshoot_line(position, "none"))

# %% [markdown]
# ## Figure 3: position control with the proposed compensation
#
# With DAW the controller state stays on the twin's (Theorem 1: equal to round-off here, the mass
# is constant) and the overshoot after 4 s is about 0.03 m (the twin itself overshoots by 0.045 m).

# %%
paper_figure(position, "daw", "Fig. 3: position control with the proposed compensation (5.1)")
print(overshoot_line(position, "daw"))

# %% [markdown]
# ## Figure 4: force control without compensation
#
# The push drives the slider away from the wall: the contact force falls to about 18 N while u
# saturates (1-6 s), x_c winds up linearly, and after 6 s the force overshoots the 50 N reference
# by about 39 N and has not settled by the end of the run.

# %%
paper_figure(force, "none", "Fig. 4: force control without compensation (5.2)")
print(overshoot_line(force, "none"))

# %% [markdown]
# ## Figure 5: force control with the proposed compensation
#
# With DAW, x_c follows the twin's (not to round-off: the wall is a real MuJoCo contact, read
# back one step late) and the overshoot after 6 s is small.

# %%
paper_figure(force, "daw", "Fig. 5: force control with the proposed compensation (5.2)")
print(overshoot_line(force, "daw"))

# %% [markdown]
# ## The six compensators
#
# Every law of the harness on both experiments, with the unsaturated twin as the last row of
# each. Overshoot is measured after the disturbance ends, on the side opposite to where it
# pushed; settling and unwinding (x_c back within the band of the twin's) count from the
# release, NaN meaning not within the 10 s run; J is eq. (12), the integral of
# |x_c - x_c,twin|^2.

# %% tags=["table"]
COLUMNS = {
    "overshoot": "overshoot",
    "peak_error_after_release": "peak |e| after release",
    "peak_abs_xc": "peak |x_c|",
    "J": "J (eq. 12)",
    "settling_time": "settling [s]",
    "unwinding_time": "unwinding [s]",
    "tracking_deviation": "||y - y_twin||_2",
}
rows = []
for experiment, outcome in (("5.1 position [m]", position), ("5.2 force [N]", force)):
    for law in [*LAWS, "unsaturated"]:
        metrics = outcome.metrics[law]
        rows.append({"experiment": experiment, "law": law,
                     **{label: float(metrics[name][0]) for name, label in COLUMNS.items()}})
table = pd.DataFrame(rows).set_index(["experiment", "law"])
pd.set_option("display.float_format", "{:.4g}".format)
table  # noqa: B018 (a notebook shows the value of its cell's last line)

# %% [markdown]
# The paper's claims, measured: DAW's overshoot against none's, and x_c's distance from the twin.

# %%
for name, outcome in (("5.1", position), ("5.2", force)):
    none, daw = outcome.metrics["none"], outcome.metrics["daw"]
    ratio = daw["overshoot"][0] / none["overshoot"][0]
    j_ratio = daw["J"][0] / none["J"][0]
    print(f"{name}: overshoot daw / none = {ratio:.3f}, J daw / J none = {j_ratio:.2g}")
    assert np.isfinite(ratio) and ratio < 0.2
