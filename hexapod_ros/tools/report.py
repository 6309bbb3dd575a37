"""Measured figures of the demo: pure analysis helpers and plots (numpy, matplotlib; no ROS).

Everything here works on arrays recorded from the simulation (``/hexapod/odom``,
``/joint_states``, the 18 command topics), never on what was commanded to the gait or the IK:

- walking: achieved speed, lateral drift and heading drift per metre from a base pose series
  (:func:`walk_metrics`, over a window of whole gait cycles from :func:`steady_window`);
- posture: the body pose relative to the ground frame O of the feet (:func:`fit_planar_pose`,
  :func:`body_in_frame`) and the attitude in the paper's convention R = Rx(roll) Ry(pitch)
  Rz(yaw) (:func:`attitude_in_frame`, :func:`heading_matching_yaw`);
- swing apex heights of one foot from its height series (:func:`swing_apexes`);
- foot slide: how far a foot moved on the floor in each stance, as a distance
  (:func:`stance_slides`) or signed along the heading (:func:`stance_displacements`);
- joint tracking: RMS error between a command stream and the measured angles, aligned in time
  with a zero-order hold (:func:`rms_tracking_error`, :func:`estimate_lag`);
- falls: the spans in which the robot counted as fallen by :mod:`hexapod_ros.tools.criteria`
  (:func:`detect_falls`).

Tables are formatted by :mod:`hexapod_ros.tools.table_format`.

Frames: world = MuJoCo's (z up, floor at z = 0). A *heading* is the yaw [rad] of a frame about
the world z axis. Rotation matrices map body vectors into the world (columns = body axes).
Angles in the functions' arguments and results are radians unless a name ends in ``_deg``.

Why the heading matters: the teleop's attitude is relative to the ground frame O, whose heading
in the world drifts as the robot walks. ``matrix_to_rpy`` of the world rotation mixes that drift
into roll and pitch (a 5 deg turn makes a 10 deg pitch read as 0.9 deg of roll), so the world
rotation is first expressed in O: ``R_O = Rz(-heading) R_world``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass

import numpy as np
from numpy.typing import ArrayLike

from hexapod_ros.core.geometry import matrix_to_rpy, rot_z
from hexapod_ros.tools.criteria import FALL_HEIGHT, FALL_TILT_DEG, fallen

__all__ = [
    'Apex',
    'Fall',
    'WalkMetrics',
    'attitude_in_frame',
    'body_in_frame',
    'cycloid_path',
    'detect_falls',
    'estimate_lag',
    'feet_world',
    'fit_planar_pose',
    'heading_matching_yaw',
    'hold_resample',
    'missed_fraction',
    'nominal_speed',
    'plot_attitude',
    'plot_foot_path',
    'plot_joint_tracking',
    'pyplot',
    'repair_whole_second_stamps',
    'rms_tracking_error',
    'stance_displacements',
    'stance_slides',
    'steady_window',
    'swing_apexes',
    'walk_metrics',
    'wall_to_sim',
    'whole_periods',
    'window_mask',
]


# --------------------------------------------------------------------------- time windows
def steady_window(
    t_start: float, t_end: float, period: float, skip: float = 0.0
) -> tuple[float, float]:
    """The longest window of whole periods in ``[t_start + skip, t_end]`` [s].

    :param t_start, t_end: the phase's time span [s].
    :param period: the gait cycle time [s] (> 0).
    :param skip: settling time left out at the start [s].
    :returns: ``(t0, t1)`` with ``t1 - t0`` a whole number (>= 1) of periods, ending as late as
        possible; if the span holds less than one period after ``skip``, the whole remaining span.
    :raises ValueError: ``period <= 0`` or an empty span.
    """
    t0 = t_start + skip
    if t_end <= t0:
        raise ValueError(f'empty window: [{t0:.3f}, {t_end:.3f}] s')
    n = whole_periods(t_start, t_end, period, skip)
    if n < 1:
        return t0, t_end
    return t_end - n * period, t_end


def whole_periods(t_start: float, t_end: float, period: float, skip: float = 0.0) -> int:
    """How many whole periods fit in ``[t_start + skip, t_end]`` (0 for an empty span) [s].

    A walk with none cannot be measured over whole gait cycles: its sway within the cycle and
    its partial swings would enter the figures.

    :raises ValueError: ``period <= 0``.
    """
    if not period > 0:
        raise ValueError(f'period must be > 0 [s], got {period}')
    return max(0, math.floor((t_end - t_start - skip) / period + 1e-9))


def repair_whole_second_stamps(t: ArrayLike) -> np.ndarray:
    """Undo a stamp that lost its second: ``(sec, round(frac * 1e9) % 1e9)`` turns a time
    just below a whole second n into n - 1 (nanosec rounds to 1e9 and wraps to 0).

    :param t: (N,) stamps [s] in arrival order. A whole-second stamp that lies more than half a
        second before the previous stamp (or, for the first, after the next) gets 1 s added.
    """
    t = np.array(t, float)
    if t.size < 2:
        return t
    whole = np.abs(t - np.round(t)) < 1e-9
    prev = np.concatenate([[t[1]], t[:-1]])
    bad = whole & (t < prev - 0.5) & (np.abs(t + 1.0 - prev) < 0.5)
    t[bad] += 1.0
    return t


def wall_to_sim(wall_ns: ArrayLike, wall_ref: ArrayLike, sim_ref: ArrayLike) -> np.ndarray:
    """Map wall-clock times onto sim time through reference pairs (wall [ns], sim [s]).

    Piecewise linear between the references (the sim's clock, paced to the wall clock, may
    run slower or pause); beyond the ends it continues at the real-time rate of the nearest
    end (sim seconds per wall second, 1:1 if it cannot be estimated).

    :param wall_ns: (...) wall times [ns] to map (integers, e.g. DDS source timestamps).
    :param wall_ref: (M,) wall times [ns] of the references, in any order.
    :param sim_ref: (M,) their sim times [s].
    """
    w = np.asarray(wall_ref, np.int64)
    s = np.asarray(sim_ref, float)
    q = np.asarray(wall_ns, np.int64)
    if w.size == 0:
        raise ValueError('wall_to_sim needs at least one reference pair')
    order = np.argsort(w, kind='stable')
    w, s = w[order], s[order]
    base = int(w[0])
    wf = (w - base) * 1e-9
    qf = (q - base) * 1e-9
    out = np.interp(qf, wf, s)
    if w.size >= 2 and wf[-1] > wf[0]:
        n = max(2, min(w.size, 50))
        lo = (s[n - 1] - s[0]) / (wf[n - 1] - wf[0]) if wf[n - 1] > wf[0] else 1.0
        hi = (s[-1] - s[-n]) / (wf[-1] - wf[-n]) if wf[-1] > wf[-n] else 1.0
    else:
        lo = hi = 1.0
    out = np.where(qf < wf[0], s[0] + (qf - wf[0]) * lo, out)
    return np.where(qf > wf[-1], s[-1] + (qf - wf[-1]) * hi, out)


def missed_fraction(sequence_numbers: Sequence[int]) -> float:
    """Share of a publisher's messages that a subscriber did not receive, from the DDS
    publication sequence numbers it did receive (consecutive integers when none is lost)."""
    seq = np.unique(np.asarray(sequence_numbers, np.int64))
    if seq.size < 2:
        return 0.0
    sent = int(seq[-1] - seq[0] + 1)
    return float(1.0 - seq.size / sent)


#: How far outside ``[t0, t1]`` a sample still counts as on the boundary [s]: far below a
#: control period, far above the rounding of times summed step by step.
TIME_TOLERANCE = 1e-6


def window_mask(t: ArrayLike, t0: float, t1: float) -> np.ndarray:
    """Boolean mask of the samples with ``t0 <= t <= t1``, within :data:`TIME_TOLERANCE`: a
    window's bounds are sample times computed another way (a stamp in nanoseconds, a time
    summed step by step), and a sample on a bound must not fall in or out by the last bit
    (the stack and the reference measured the same walk over windows a tick apart: 0.13 %)."""
    t = np.asarray(t, float)
    return (t >= t0 - TIME_TOLERANCE) & (t <= t1 + TIME_TOLERANCE)


# --------------------------------------------------------------------------- walking
@dataclass(frozen=True)
class WalkMetrics:
    """Straight-walking figures over one window.

    Attributes:
        duration: window length [s].
        distance: displacement along the start heading, positive in the commanded direction [m].
        speed: ``distance / duration`` [m/s].
        lateral: displacement perpendicular to the start heading, positive to the robot's left
            [m].
        lateral_per_m: ``lateral / |distance|`` [m/m].
        heading_change_deg: change of heading, positive = turned left [deg].
        heading_per_m_deg: ``heading_change_deg / |distance|`` [deg/m].
    """

    duration: float
    distance: float
    speed: float
    lateral: float
    lateral_per_m: float
    heading_change_deg: float
    heading_per_m_deg: float

    def as_dict(self) -> dict[str, float]:
        return asdict(self)


def walk_metrics(
    t: ArrayLike, xyz: ArrayLike, heading: ArrayLike, direction: float = 1.0
) -> WalkMetrics:
    """Speed and drift of a walk from the base pose series of one window.

    Compare the first and the last sample (a window of whole gait cycles starts and ends at the
    same gait phase, so the body's sway within a cycle cancels).

    :param t: (N,) sim time [s], increasing, N >= 2.
    :param xyz: (N, 3) or (N, 2) base position in the world [m].
    :param heading: (N,) yaw of the body's x axis in the world [rad] (unwrapped here).
    :param direction: +1 for a forward walk, -1 for backward: distance and speed are positive
        when the robot went the commanded way.
    """
    t = np.asarray(t, float)
    p = np.asarray(xyz, float)[:, :2]
    h = np.unwrap(np.asarray(heading, float))
    if t.size < 2 or t[-1] <= t[0]:
        raise ValueError('walk_metrics needs at least two samples spanning a positive time')
    d = p[-1] - p[0]
    c, s = math.cos(h[0]), math.sin(h[0])
    along = float(d[0] * c + d[1] * s) * float(np.sign(direction) or 1.0)
    lateral = float(-d[0] * s + d[1] * c)
    dur = float(t[-1] - t[0])
    dh = math.degrees(float(h[-1] - h[0]))
    dist = abs(along)
    return WalkMetrics(
        duration=dur,
        distance=along,
        speed=along / dur,
        lateral=lateral,
        lateral_per_m=lateral / dist if dist > 0 else math.inf,
        heading_change_deg=dh,
        heading_per_m_deg=dh / dist if dist > 0 else math.inf,
    )


def nominal_speed(step_length: float, duty: float, cycle_time: float) -> float:
    """Fastest straight speed of a gait [m/s]: one ``step_length`` [m] per stance of
    ``duty * cycle_time`` [s] (tripod, 0.08 m, duty 0.5, 1 s: 0.16 m/s)."""
    return step_length / (duty * cycle_time)


# --------------------------------------------------------------------------- attitude and pose
def attitude_in_frame(rot_world: ArrayLike, heading: ArrayLike) -> np.ndarray:
    """Attitude (roll, pitch, yaw) [rad], (..., 3), of the body relative to a level frame of the
    given heading: ``matrix_to_rpy(Rz(-heading) @ rot_world)`` (paper's Rx Ry Rz, REP 103).

    :param rot_world: (..., 3, 3) body rotation in the world.
    :param heading: (...) yaw of the reference frame (the ground frame O) in the world [rad].
    """
    r = np.asarray(rot_world, float)
    rz = rot_z(-np.asarray(heading, float))
    return np.stack(matrix_to_rpy(rz @ r), axis=-1)


def heading_matching_yaw(rot_world: ArrayLike, yaw: ArrayLike) -> np.ndarray:
    """Heading [rad] of the level frame in which the body's yaw (paper's convention) is ``yaw``.

    When the frame O's heading is not known separately (while walking), attributing the
    commanded yaw to the body and the rest of the world yaw to O gives roll and pitch that
    depend only on the body's tilt against the floor, not on where the robot points.

    :param rot_world: (..., 3, 3) body rotation in the world.
    :param yaw: (...) the body's yaw in the frame [rad] (usually the commanded yaw).
    :returns: (...) heading ``psi`` with ``attitude_in_frame(rot_world, psi)[..., 2] == yaw``
        (and ``cos(pitch) cos(yaw) > 0`` from the solution chosen).
    """
    a = np.asarray(rot_world, float)
    y = np.asarray(yaw, float)
    # Rz(-psi) A has row 0 = c A[0] + s A[1]; its yaw is atan2(-R01, R00). Want the vector
    # (R00, -R01) = c u + s v parallel (positively) to e = (cos y, sin y).
    u = np.stack([a[..., 0, 0], -a[..., 0, 1]], axis=-1)
    v = np.stack([a[..., 1, 0], -a[..., 1, 1]], axis=-1)
    e = np.stack([np.cos(y), np.sin(y)], axis=-1)
    ue = u[..., 0] * e[..., 1] - u[..., 1] * e[..., 0]
    ve = v[..., 0] * e[..., 1] - v[..., 1] * e[..., 0]
    psi = np.arctan2(-ue, ve)  # c * ue + s * ve = 0
    c, s = np.cos(psi), np.sin(psi)
    along = ((c[..., None] * u + s[..., None] * v) * e).sum(axis=-1)
    flipped = np.arctan2(-np.sin(psi), -np.cos(psi))  # psi + pi, wrapped to (-pi, pi]
    return np.where(along < 0, flipped, psi)


def fit_planar_pose(
    points_world: ArrayLike, points_frame: ArrayLike
) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares planar rigid fit ``world_xy ~ Rz(heading) frame_xy + origin`` (2-D Kabsch).

    Used with the six measured feet in the world and the neutral feet in the ground frame O to
    find where O is: its origin (x, y) in the world and its heading.

    :param points_world: (..., K, 2 or 3) points in the world [m] (z ignored).
    :param points_frame: (K, 2 or 3) the same points in the frame [m] (z ignored).
    :returns: ``(origin (..., 2) [m], heading (...) [rad])``.
    """
    pw = np.asarray(points_world, float)[..., :2]
    pf = np.asarray(points_frame, float)[..., :2]
    cw = pw.mean(axis=-2)
    cf = pf.mean(axis=-2)
    a = pf - cf
    b = pw - cw[..., None, :]
    cross = (a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]).sum(axis=-1)
    dot = (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]).sum(axis=-1)
    heading = np.arctan2(cross, dot)
    c, s = np.cos(heading), np.sin(heading)
    rcf = np.stack([c * cf[..., 0] - s * cf[..., 1], s * cf[..., 0] + c * cf[..., 1]], axis=-1)
    return cw - rcf, heading


def body_in_frame(base_xyz: ArrayLike, origin_xy: ArrayLike, heading: ArrayLike) -> np.ndarray:
    """Position of ``base_link`` (..., 3) in a frame on the floor with that origin and heading
    [m]: x, y rotated into the frame, z unchanged (height above the floor)."""
    b = np.asarray(base_xyz, float)
    o = np.asarray(origin_xy, float)
    h = np.asarray(heading, float)
    dx, dy = b[..., 0] - o[..., 0], b[..., 1] - o[..., 1]
    c, s = np.cos(h), np.sin(h)
    return np.stack([c * dx + s * dy, -s * dx + c * dy, b[..., 2]], axis=-1)


def feet_world(base_xyz: ArrayLike, rot_world: ArrayLike, feet_body: ArrayLike) -> np.ndarray:
    """Feet in the world (..., K, 3) [m] from the base pose and the feet in ``base_link``
    (forward kinematics of the measured joint angles)."""
    b = np.asarray(base_xyz, float)
    r = np.asarray(rot_world, float)
    f = np.asarray(feet_body, float)
    return np.einsum('...ij,...kj->...ki', r, f) + b[..., None, :]


# --------------------------------------------------------------------------- swing apex
@dataclass(frozen=True)
class Apex:
    """One swing of one foot: lift-off, apex and touchdown times [s], apex height above the
    foot's stance level [m]."""

    t_lift: float
    t_apex: float
    t_touch: float
    height: float


def swing_apexes(
    t: ArrayLike, z: ArrayLike, threshold: float = 0.01, ground: float | None = None
) -> list[Apex]:
    """The complete swings of one foot and their apex heights.

    A swing is a maximal run of samples with ``z - ground > threshold``; runs that touch the
    first or the last sample are incomplete and left out.

    :param t: (N,) time [s].
    :param z: (N,) foot sole height in the world [m].
    :param threshold: lift above the stance level that counts as swinging [m].
    :param ground: the stance level [m]; default the median of the samples within
        ``threshold`` of the lowest one (the sole's contact depth).
    """
    t = np.asarray(t, float)
    z = np.asarray(z, float)
    if t.shape != z.shape or t.ndim != 1:
        raise ValueError(f't and z must be equal-length 1-D arrays, got {t.shape}, {z.shape}')
    if z.size == 0:
        return []
    if ground is None:
        low = z.min()
        ground = float(np.median(z[z <= low + threshold]))
    up = (z - ground) > threshold
    edges = np.diff(up.astype(np.int8))
    starts = np.flatnonzero(edges == 1) + 1
    ends = np.flatnonzero(edges == -1) + 1  # exclusive
    out = []
    for a in starts:  # one iteration per swing, not per sample
        after = ends[ends > a]
        if after.size == 0:
            break
        b = int(after[0])
        i = a + int(np.argmax(z[a:b]))
        out.append(Apex(float(t[a]), float(t[i]), float(t[b - 1]), float(z[i] - ground)))
    return out


def stance_displacements(down: ArrayLike, xy: ArrayLike, heading: ArrayLike) -> np.ndarray:
    """How far a point moved during each complete stance of one foot [m].

    With the foot's world position this is how far the foot slid on the floor; with its
    position relative to the body (world axes), minus the stride the body made over it.

    :param down: (N,) bool, the foot is loaded (contact force above a threshold).
    :param xy: (N, 2) the point's position [m].
    :param heading: (N,) the robot's heading [rad]; the displacement is measured along it.
    :returns: (S,) displacement from the first to the last loaded sample of each stance, along
        the heading at its start (positive = forward), for the runs of ``down`` that do not
        touch the ends.
    """
    d = np.asarray(down, bool)
    p = np.asarray(xy, float)[:, :2]
    h = np.asarray(heading, float)
    edges = np.diff(d.astype(np.int8))
    starts = np.flatnonzero(edges == 1) + 1
    ends = np.flatnonzero(edges == -1)  # last loaded sample
    out = []
    for a in starts:  # one iteration per stance
        after = ends[ends >= a]
        if after.size == 0:
            break
        b = int(after[0])
        dv = p[b] - p[a]
        out.append(dv[0] * math.cos(h[a]) + dv[1] * math.sin(h[a]))
    return np.array(out, float)


def stance_slides(down: ArrayLike, xy: ArrayLike) -> np.ndarray:
    """How far a foot slid on the floor during each complete stance [m]: the distance (in the
    plane, any direction) from its first to its last loaded sample.

    Unlike :func:`stance_displacements` this is never negative: a slip forward and one backward
    do not cancel in a mean.

    :param down: (N,) bool, the foot is loaded (contact force above a threshold).
    :param xy: (N, 2) the foot's position in the world [m].
    :returns: (S,) one distance per run of ``down`` that does not touch the ends.
    """
    d = np.asarray(down, bool)
    p = np.asarray(xy, float)[:, :2]
    edges = np.diff(d.astype(np.int8))
    starts = np.flatnonzero(edges == 1) + 1
    ends = np.flatnonzero(edges == -1)  # last loaded sample
    if starts.size == 0:
        return np.zeros(0)
    after = np.searchsorted(ends, starts)  # the first end at or after each start
    keep = after < ends.size
    a, b = starts[keep], ends[after[keep]]
    return np.linalg.norm(p[b] - p[a], axis=1)


def cycloid_path(
    step_length: float, step_height: float, n: int = 200
) -> tuple[np.ndarray, np.ndarray]:
    """The paper's Eq. (11) swing, continuous: ``x = L / (2 pi) (t - sin t)``,
    ``z = H / 2 (1 - cos t)`` for ``t`` in [0, 2 pi], from ``x = 0`` to ``x = L`` [m]."""
    tt = np.linspace(0.0, 2.0 * np.pi, n)
    return step_length / (2 * np.pi) * (tt - np.sin(tt)), step_height / 2 * (1 - np.cos(tt))


# --------------------------------------------------------------------------- joint tracking
def hold_resample(t_src: ArrayLike, v_src: ArrayLike, t_query: ArrayLike) -> np.ndarray:
    """Zero-order hold: the last value at or before each query time (NaN before the first).

    This is what the sim does with a command: it holds the latest one until the next arrives.

    :param t_src: (M,) non-decreasing times [s]; :param v_src: (M,) or (M, J) values.
    :param t_query: (N,) times [s]. :returns: (N,) or (N, J).
    """
    ts = np.asarray(t_src, float)
    vs = np.asarray(v_src, float)
    tq = np.asarray(t_query, float)
    idx = np.searchsorted(ts, tq, side='right') - 1
    out = vs[np.maximum(idx, 0)].astype(float)
    out[idx < 0] = np.nan
    return out


def rms_tracking_error(
    t_cmd: ArrayLike, q_cmd: ArrayLike, t_meas: ArrayLike, q_meas: ArrayLike, lag: float = 0.0
) -> np.ndarray:
    """RMS of ``command - measured`` over the measured samples [rad].

    The command at a measured time t is the last one received at or before ``t - lag``
    (:func:`hold_resample`); samples before the first command are left out.

    :param t_cmd: (M,) command times [s]; :param q_cmd: (M,) or (M, J) commands [rad].
    :param t_meas: (N,) measurement times [s]; :param q_meas: (N,) or (N, J) angles [rad].
    :param lag: delay of the measurement behind the command [s] (0: the true error).
    :returns: RMS per joint, () or (J,).
    """
    ref = hold_resample(t_cmd, q_cmd, np.asarray(t_meas, float) - lag)
    err = ref - np.asarray(q_meas, float)
    ok = ~np.isnan(err)
    if not ok.any():
        return np.full(err.shape[1:], np.nan)
    return np.sqrt(np.nanmean(np.where(ok, err, np.nan) ** 2, axis=0))


def estimate_lag(
    t_cmd: ArrayLike,
    q_cmd: ArrayLike,
    t_meas: ArrayLike,
    q_meas: ArrayLike,
    max_lag: float = 0.1,
    step: float = 0.002,
) -> float:
    """The delay in ``[0, max_lag]`` [s] that minimises the summed squared tracking error
    (grid search with ``step``): how far the measured angles trail the commands."""
    lags = np.arange(0.0, max_lag + step / 2, step)
    cost = [
        float(np.nansum(rms_tracking_error(t_cmd, q_cmd, t_meas, q_meas, lag) ** 2))
        for lag in lags
    ]
    return float(lags[int(np.argmin(cost))])


# --------------------------------------------------------------------------- falls
@dataclass(frozen=True)
class Fall:
    """A span of samples in which the robot counted as fallen."""

    t_start: float
    t_end: float
    min_height: float  # [m]
    max_tilt_deg: float  # [deg]


def detect_falls(
    t: ArrayLike,
    height: ArrayLike,
    tilt: ArrayLike,
    min_height: float = FALL_HEIGHT,
    max_tilt_deg: float = FALL_TILT_DEG,
) -> list[Fall]:
    """Spans where the base is below ``min_height`` [m] or tilted beyond ``max_tilt_deg``
    (:func:`hexapod_ros.tools.criteria.fallen`).

    :param t: (N,) time [s]; :param height: (N,) base height [m]; :param tilt: (N,) [deg]
        (:func:`hexapod_ros.tools.criteria.tilt_deg`).
    """
    t = np.asarray(t, float)
    z = np.asarray(height, float)
    a = np.asarray(tilt, float)
    bad = fallen(z, a, min_height, max_tilt_deg)
    if not bad.any():
        return []
    padded = np.concatenate([[False], bad, [False]]).astype(np.int8)
    starts = np.flatnonzero(np.diff(padded) == 1)
    ends = np.flatnonzero(np.diff(padded) == -1)  # exclusive
    return [
        Fall(float(t[s]), float(t[e - 1]), float(z[s:e].min()), float(a[s:e].max()))
        for s, e in zip(starts, ends, strict=True)
    ]


# --------------------------------------------------------------------------- plots
def pyplot():
    """``matplotlib.pyplot`` on the file-only Agg backend (no display needed)."""
    import matplotlib

    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    return plt


def plot_foot_path(
    path: str,
    runs: Sequence[tuple[str, np.ndarray, np.ndarray]],
    step_length: float,
    step_height: float,
    x_start: float,
    keyframes: np.ndarray | None = None,
    title: str = '',
) -> str:
    """Side view of a foot's path relative to the body against the cycloid of Eq. (11).

    :param runs: (label, x (N,), z (N,)) per data set: foot x relative to the body along the
        heading [m] and sole height above the floor [m] over one cycle.
    :param x_start: lift-off x of the ideal swing [m] (neutral x - step_length / 2).
    :param keyframes: (s + 1, 2) normalised keyframes (u, w) of the gait's swing, drawn as dots.
    """
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 3.4), dpi=100)
    cx, cz = cycloid_path(step_length, step_height)
    ax.plot(
        1e3 * (x_start + cx),
        1e3 * cz,
        'k--',
        lw=1.5,
        label=f'Eq. 11 cycloid (L = {1e3 * step_length:.0f} mm, H = {1e3 * step_height:.0f} mm)',
    )
    ax.plot(
        1e3 * np.array([x_start, x_start + step_length]), [0, 0], 'k:', lw=1, label='ideal stance'
    )
    if keyframes is not None:
        ax.plot(
            1e3 * (x_start + step_length * keyframes[:, 0]),
            1e3 * step_height * keyframes[:, 1],
            'ko',
            ms=4,
            label='keyframes (s)',
        )
    for label, x, z in runs:
        ax.plot(1e3 * np.asarray(x), 1e3 * np.asarray(z), lw=1.6, label=label)
    ax.set_xlabel('foot x relative to the body, along the heading [mm]')
    ax.set_ylabel('foot height [mm]')
    ax.set_title(title or 'Foot path over one gait cycle (side view)')
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc='upper right')
    ax.set_ylim(-5, 1e3 * step_height * 1.6)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_joint_tracking(
    path: str,
    t: np.ndarray,
    q_cmd: np.ndarray,
    q_meas: np.ndarray,
    labels: Sequence[str],
    title: str = '',
) -> str:
    """Commanded (step-held) vs measured angles of a few joints over time.

    :param t: (N,) time [s]; :param q_cmd, q_meas: (N, J) [rad]; :param labels: J names.
    """
    plt = pyplot()
    j = q_meas.shape[1]
    fig, axes = plt.subplots(j, 1, figsize=(6.4, 1.6 + 1.3 * j), dpi=100, sharex=True)
    axes = np.atleast_1d(axes)
    for k, ax in enumerate(axes):
        ax.plot(t, np.degrees(q_cmd[:, k]), 'k--', lw=1.2, label='commanded')
        ax.plot(t, np.degrees(q_meas[:, k]), lw=1.4, label='measured')
        ax.set_ylabel(f'{labels[k]} [deg]')
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7, loc='upper right')
    axes[-1].set_xlabel('sim time [s]')
    axes[0].set_title(title or 'Joint angles: command topics vs /joint_states')
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def plot_attitude(
    path: str,
    t_cmd: np.ndarray,
    rpy_cmd_deg: np.ndarray,
    series: Sequence[tuple[str, np.ndarray, np.ndarray]],
    spans: Sequence[tuple[float, float, str]] = (),
    walking: Sequence[tuple[float, float]] = (),
    title: str = '',
    xlabel: str = 'sim time [s]',
) -> str:
    """Measured body roll and pitch against their command over time.

    :param t_cmd: (N,) time [s]; :param rpy_cmd_deg: (N, >= 2) commanded roll, pitch [deg].
    :param series: (label, t (M,), rpy (M, >= 2) [deg]) per measured data set.
    :param spans: (t0, t1, label) of the phases, labelled at the top.
    :param walking: (t0, t1) spans in which the robot walked (shaded).
    """
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9.6, 4.8), dpi=100, sharex=True)
    for k, (ax, name) in enumerate(zip(axes, ('roll', 'pitch'), strict=False)):
        for a, b in walking:
            ax.axvspan(a, b, color='tab:green', alpha=0.08, lw=0)
        ax.plot(t_cmd, rpy_cmd_deg[:, k], 'k--', lw=1.2, label='commanded')
        for label, t, rpy in series:
            ax.plot(t, rpy[:, k], lw=1.1, label=label)
        ax.set_ylabel(f'{name} [deg]')
        ax.grid(alpha=0.3)
    for a, b, label in spans:
        axes[0].text(
            0.5 * (a + b),
            1.02,
            label,
            transform=axes[0].get_xaxis_transform(),
            rotation=60,
            fontsize=6,
            ha='left',
            va='bottom',
        )
    axes[0].legend(fontsize=7, loc='lower left')
    axes[-1].set_xlabel(f'{xlabel}  (shaded: walking)')
    if title:
        fig.suptitle(title, fontsize=9, y=0.995)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
