"""Single-foot trajectories: the paper's cycloid swing (Eq. 11) and the straight stance.

The paper's Eq. (11) moves a foot from its lift-off point to its touchdown point along a
cycloid in the plane of the step, with ``s`` (the *smooth factor*) intermediate points::

    t_n = n * 2 pi / s                          n = 0 .. s
    x_n = x_s + L / (2 pi) * (t_n - sin t_n)    progress along the stride
    z_n = z_s + H / 2 * (1 - cos t_n)           height above the ground

Here the cycloid is written in normalised form, independent of the stride and the height:

* ``u = (t - sin t) / (2 pi)`` is the fraction of the stride covered (0 at lift-off, 1 at
  touchdown), monotone non-decreasing;
* ``w = (1 - cos t) / 2`` is the fraction of the step height (0 on the ground, 1 at the apex).

Unlike the original code, which sampled ``n = 0 .. s - 1`` and so never reached the apex (for
s = 4 its step height was about 0.038 m instead of 0.04 m), the keyframes run over
``n = 0 .. s``: for even ``s`` keyframe ``n = s / 2`` is the apex (``t = pi``) and the foot
rises to exactly the step height ``H``.  For odd ``s`` the apex falls between two keyframes and
the curve through the keyframes peaks at ``(1 - cos(pi (s - 1) / s)) / 2`` of ``H`` (0.75 H for
s = 3); use an even ``s`` to reach ``H``.

Commands are streamed at a higher rate than one per keyframe: :class:`SwingProfile` is a smooth
curve through the keyframes (piecewise cubic Hermite with monotone Fritsch–Carlson slopes),
so the foot "moves smoothly between the s keyframes" without overshooting them.

The stance (the paper's power stroke) is a straight line on the ground, :func:`stance_point`.

All points are 3-vectors in one Cartesian frame (the ground frame O in this package) [m].
Pure numpy; vectorised over any leading shape (six legs at once).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

#: Smallest smooth factor: two keyframe intervals, up to the apex and down again.
MIN_SMOOTH_FACTOR = 2


def validate_smooth_factor(s: int) -> int:
    """Return ``s`` as an int, or raise ValueError unless it is an integer >= 2."""
    if isinstance(s, bool) or not isinstance(s, (int, np.integer)):
        if isinstance(s, (float, np.floating)) and float(s).is_integer():
            s = int(s)
        else:
            raise ValueError(
                f'smooth factor s must be an integer >= {MIN_SMOOTH_FACTOR}, got {s!r}'
            )
    s = int(s)
    if s < MIN_SMOOTH_FACTOR:
        raise ValueError(
            f'smooth factor s must be an integer >= {MIN_SMOOTH_FACTOR} (the swing needs at least '
            f'a rise and a fall), got {s}'
        )
    return s


def cycloid_keyframes(s: int) -> np.ndarray:
    """The ``s + 1`` normalised keyframes of the paper's Eq. (11) cycloid swing.

    :param s: smooth factor (number of keyframe intervals), an integer >= 2.
    :returns: ``(s + 1, 2)`` array of ``(u, w)`` at ``n = 0 .. s`` with ``t_n = 2 pi n / s``:
        ``u = (t - sin t) / (2 pi)`` the fraction of the stride (0 .. 1), ``w = (1 - cos t) / 2``
        the fraction of the step height (0 .. 1).  Row 0 is ``(0, 0)``, row ``s`` is ``(1, 0)``;
        for even ``s`` row ``s / 2`` is ``(0.5, 1)``, the apex.  For odd ``s`` the apex is not
        sampled (the highest keyframes are below 1).
    :raises ValueError: if ``s`` is not an integer >= 2.
    """
    s = validate_smooth_factor(s)
    n = np.arange(s + 1)
    t = 2.0 * np.pi * n / s
    u = (t - np.sin(t)) / (2.0 * np.pi)
    w = (1.0 - np.cos(t)) / 2.0
    # Exact end points and apex (sin(2 pi), cos(pi) are not exact in floating point).
    u[0], w[0], u[-1], w[-1] = 0.0, 0.0, 1.0, 0.0
    if s % 2 == 0:
        u[s // 2], w[s // 2] = 0.5, 1.0
    return np.stack([u, w], axis=1)


def _monotone_slopes(y: np.ndarray, h: float) -> np.ndarray:
    """Fritsch–Carlson slopes for equally spaced samples ``y`` (spacing ``h``).

    Interior slopes are the harmonic mean of the neighbouring secant slopes when they have the
    same sign, else 0 (a local extremum stays at its keyframe); the end slopes are 0, which
    matches the cycloid's own zero velocity at lift-off and touchdown.  These slopes satisfy
    the Fritsch–Carlson monotonicity condition on every interval, so the Hermite curve is
    monotone between keyframes and never overshoots them.
    """
    delta = np.diff(y) / h
    d = np.zeros_like(y)
    left, right = delta[:-1], delta[1:]
    same = left * right > 0.0
    with np.errstate(divide='ignore', invalid='ignore'):
        harmonic = 2.0 * left * right / (left + right)
    d[1:-1] = np.where(same, harmonic, 0.0)
    return d


class SwingProfile:
    """Smooth normalised swing curve ``tau -> (u, w)`` through the cycloid keyframes.

    The keyframe parameter is ``tau_n = n / s`` (swing progress in time, 0 at lift-off, 1 at
    touchdown).  Each coordinate is a piecewise cubic Hermite curve over the keyframes with
    monotone (Fritsch–Carlson, PCHIP-like) slopes, so that

    * it passes exactly through every keyframe of :func:`cycloid_keyframes`;
    * ``u`` is monotone non-decreasing and ``0 <= w <= 1`` (no overshoot);
    * both have zero slope at ``tau = 0`` and ``tau = 1`` (the foot leaves and reaches the
      ground with zero velocity relative to its straight path, as the cycloid does).

    The slopes are computed once here; build a new profile only when ``s`` changes.

    :param s: smooth factor, an integer >= 2 (see :func:`cycloid_keyframes`).
    """

    def __init__(self, s: int) -> None:
        self.s: int = validate_smooth_factor(s)
        #: ``(s + 1, 2)`` keyframes ``(u, w)``.
        self.keyframes: np.ndarray = cycloid_keyframes(self.s)
        self.keyframes.setflags(write=False)
        h = 1.0 / self.s
        #: ``(s + 1, 2)`` slopes d(u, w)/d tau at the keyframes.
        self.slopes: np.ndarray = np.stack(
            [_monotone_slopes(self.keyframes[:, c], h) for c in range(2)], axis=1
        )
        self.slopes.setflags(write=False)
        # Per keyframe interval i: (y_i, d_i, y_i+1, d_i+1), ``(s, 4, 2)``, for one lookup a call.
        self._ends = np.stack(
            [self.keyframes[:-1], self.slopes[:-1], self.keyframes[1:], self.slopes[1:]], axis=1
        )
        self._h = 1.0 / self.s

    @property
    def apex(self) -> float:
        """Highest ``w`` of the curve: 1 for even ``s``, below 1 for odd ``s``."""
        return float(self.keyframes[:, 1].max())

    def __call__(self, tau: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Evaluate the curve.

        :param tau: swing progress, any shape; clipped to ``[0, 1]``.
        :returns: ``(u, w)``, each of the shape of ``tau``: stride fraction and height fraction.
        """
        tau = np.asarray(tau, dtype=float).clip(0.0, 1.0)  # (np.clip without its wrapper)
        x = tau * self.s
        i = np.minimum(x.astype(int), self.s - 1)  # x >= 0: truncation is the floor
        r = x - i  # local parameter in [0, 1]
        r2 = r * r
        r3 = r2 * r  # = r * r * r, evaluated left to right
        h00 = 2.0 * r3 - 3.0 * r2 + 1.0
        h10 = r3 - 2.0 * r2 + r
        h01 = -2.0 * r3 + 3.0 * r2
        h11 = r3 - r2
        h = self._h
        ends = self._ends[i]
        y0, d0, y1, d1 = ends[..., 0, :], ends[..., 1, :], ends[..., 2, :], ends[..., 3, :]
        out = (
            h00[..., None] * y0
            + (h10 * h)[..., None] * d0
            + h01[..., None] * y1
            + (h11 * h)[..., None] * d1
        )
        return out[..., 0], out[..., 1]

    def __repr__(self) -> str:
        return f'SwingProfile(s={self.s})'


def swing_point(
    p_lift: ArrayLike,
    p_touch: ArrayLike,
    tau: ArrayLike,
    height: ArrayLike,
    profile: SwingProfile,
) -> np.ndarray:
    """Foot position during the swing (the paper's Eq. 11, return stroke).

    The foot moves along the straight ground line from ``p_lift`` to ``p_touch`` with the
    cycloid's progress ``u(tau)`` (for straight walking the lateral coordinate stays constant,
    as in Eq. 11), and rises above that line by ``w(tau) * height``::

        p = p_lift + u (p_touch - p_lift) + (0, 0, w height)

    The ground height is interpolated linearly between the two points (with the same ``u``);
    in practice both lie on the ground, z = 0.

    :param p_lift: ``(..., 3)`` lift-off point [m].
    :param p_touch: ``(..., 3)`` touchdown point [m].
    :param tau: ``(...)`` swing progress in time, 0 .. 1 (clipped).
    :param height: step height [m], a float or ``(...)``.
    :param profile: the :class:`SwingProfile` to follow.
    :returns: ``(..., 3)`` foot position [m].
    """
    p_lift = np.asarray(p_lift, dtype=float)
    p_touch = np.asarray(p_touch, dtype=float)
    u, w = profile(tau)
    p = p_lift + u[..., None] * (p_touch - p_lift)
    p[..., 2] = p[..., 2] + w * np.asarray(height, dtype=float)
    return p


def stance_point(p_start: ArrayLike, p_end: ArrayLike, tau: ArrayLike) -> np.ndarray:
    """Foot position during the stance: the straight line from ``p_start`` to ``p_end``.

    :param p_start: ``(..., 3)`` touchdown point [m].
    :param p_end: ``(..., 3)`` lift-off point [m].
    :param tau: ``(...)`` stance progress, 0 .. 1 (clipped).
    :returns: ``(..., 3)`` ``p_start + tau (p_end - p_start)`` [m].
    """
    p_start = np.asarray(p_start, dtype=float)
    p_end = np.asarray(p_end, dtype=float)
    tau = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    return p_start + tau[..., None] * (p_end - p_start)
