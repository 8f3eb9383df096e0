"""Rerun recordings of a finished scenario, for replay in the rerun viewer.

`write_recording(outcome, path)` writes one `.rrd` file holding every compensator's saturated run
and the unsaturated twin, a 3D scene per run (the URDF arm driven by the run's joint values,
tinted with the run's colour, the wall, the end-effector path, the contact force, the push and
the joints at their limit) and a blueprint, embedded in the file, that opens the 3D view (a strip
framed on every arm) above time-series panels overlaying the runs, the side panels collapsed.

Every time-varying value is on the timeline `sim_time` (a duration: the simulation time t_k of
sample k, rounded to whole nanoseconds). A time-series entity holds what one panel of the
blueprint draws, one named, coloured series per run (the viewer selects entities, not series):
with RUN a compensator (`none`, `daw`, ...) or `unsaturated` (the twin), JOINT a joint of the
URDF and OUTPUT a controlled output, the entity paths (and their series) are

    JOINT/q                joint position q [m or rad] (series: RUN)
    JOINT/effort           commanded force u of eq. (9) (`RUN u`), applied sat(u) (`RUN sat(u)`)
                           [N or N m], and for a limited joint the effort limit +-u_max
                           (`effort limit`, twice)
    JOINT/d                disturbance force d [N or N m] (RUN)
    OUTPUT/q               for joint-position outputs (OUTPUT = JOINT): every run's q and the
                           reference q_d (`reference`, the same for every run: once); or
    wall/f_e               the wall-force output [N] (force control, sec. 5.2) and f_d; or
    OUTPUT/y               a task-space output (OUTPUT = f_e [N], t1, t2, n, x, y, z [m], rx, ry,
                           rz; dawr_mj.control.task_space) and y_d
    OUTPUT/e               tracking error y - y_d (RUN)
    OUTPUT/x_c             controller state x_c (the PID's integral of e + x_aw,pos, eq. 8)
    OUTPUT/x_aw/pos        compensator state, position part (eq. 18); not for the twin, which
    OUTPUT/x_aw/vel        runs no compensator (x_aw = 0); velocity part
    wall/f_wall            normal force the wall exerts on the robot [N] (scenarios with a wall)
    JOINT/q_measured, JOINT/qd_measured, wall/f_wall_measured
                           with imperfect sensing, what the controller read (`RUN measured`)
    PANEL/disturbance      under each of the entities above, a bar over the disturbance windows
                           along the bottom of its panel (`disturbance on: ...`)
    events                 disturbance windows opening and closing, runs diverging (a text log)

    RUN/ROBOT/...          the URDF's visual geometry, as rerun's URDF loader logs it (ROBOT is
                           the URDF's robot name; a mesh that cannot be found is left out);
                           its frames are named RUN/LINK
    RUN/scene              the run's place in the 3D view (runs stand side by side along y), its
                           name under its robot and the wall plane (point and normal of the
                           scenario); RUN/scene/mount hangs the URDF's root link there, and
                           RUN/scene/urdf_transforms holds the URDF's fixed joint transforms
    RUN/scene/joints       every moving joint's transform over time (from the run's q), one
                           entity: each transform names its child frame RUN/LINK
    RUN/scene/end_effector the end-effector point over time, and its whole path
    RUN/scene/contact_force  the wall's force on the robot, an arrow at the contact point
    RUN/scene/push         while an `ee_wrench` acts, an arrow ending on the point it pushes,
                           along its force, labelled `push F N` (nothing outside its window)
    RUN/scene/saturated    a sphere at the origin of each joint whose actuator is at its limit
                           (u != sat(u)), none while none is (no entity for the twin)
    info                   the scenario, the metrics table, the run order and these paths

So for the paper's slider, the series `daw` of `slider/x_c` is DAW's integrator state and
`unsaturated` of `slider/q` the twin's position. Static parts (styles, the wall, the path) are
logged once per entity, every archetype of one entity in one call; each entity's samples go in
one `send_columns`. What is sent is thinned for the viewer, never altered: an entity's series
keep the samples that their drawn lines need to stay within a stated tolerance of every sample
(`signals`), the 3D scene is sampled every `VIEW_PERIOD` and a joint is sent again only once it
has moved (`scene`); every value sent is the trace's own, at its own time. Contact-force arrows
are scaled so that the largest contact force of the recording is drawn half as long as the scene
is large, push arrows so that the largest push is a quarter; `info` states the scales.

Modules: `layout` (entity names, colours), `signals` (time series, limits, events), `scene` (the
3D arms), `viewer_urdf` (the URDF copy the viewer reads), `blueprint`, `info`, `writer`.
"""

from dawr_mj.io.recording.blueprint import build_blueprint
from dawr_mj.io.recording.layout import TIMELINE, RecordingLayout
from dawr_mj.io.recording.scene import VIEW_PERIOD, end_effector_frame
from dawr_mj.io.recording.signals import SERIES_TOLERANCE
from dawr_mj.io.recording.writer import RecordingOverhead, log_outcome, measure_overhead, write_recording
from dawr_mj.io.rrd_file import APPLICATION_ID, RECORDING_FILE

__all__ = [
    "APPLICATION_ID",
    "RECORDING_FILE",
    "SERIES_TOLERANCE",
    "TIMELINE",
    "VIEW_PERIOD",
    "RecordingLayout",
    "RecordingOverhead",
    "build_blueprint",
    "end_effector_frame",
    "log_outcome",
    "measure_overhead",
    "write_recording",
]
