"""Flight models: what each gives (:class:`FlightModel`), and ArduPilot Copter's (:class:`AutopilotModel`).

A flight model times the waypoints a mission flies, and gives the planners
the per-move and per-turn surrogate of that time
(:meth:`aerocover.cost.CostModel.move_weights`,
:meth:`aerocover.cost.CostModel.turn_weights`). Three satisfy
:class:`FlightModel`: :class:`AutopilotModel` here (the default), the
earlier :class:`aerocover.point_mass.PointMassModel`, and
:class:`aerocover.terrain.TerrainFlight`, which adds the climbs and descents
over the ground to either.

ArduPilot Copter
================
:class:`AutopilotModel` follows how Copter's waypoint navigation (AC_WPNav
with S-curves, ``libraries/AP_Math/SCurve.cpp``) builds the position
target, then fits the two numbers the code does not fix.

Legs
----
Every leg (straight line between consecutive waypoints, length ``L``) gets
its own S-curve from rest to rest: a jerk-limited speed profile whose jerk
rises and falls as raised cosines of duration ``tj`` (``jerk_time``), with
jerk ``J`` (``jerk``), acceleration at most ``A`` (``accel``) and speed at
most ``v`` (``speed``). Accelerating from rest to a peak ``V`` takes

    V <= V* = A tj + A^2/J:  a = J (sqrt(tj^2 + 4 V/J) - tj) / 2,  Ta = 2 (tj + a/J)
    V >  V*:                 a = A,  Ta = 2 (tj + A/J) + (V - V*)/A

and covers ``V Ta / 2`` metres. A short leg cannot reach cruise speed: its
peak is the largest ``V <= v`` with ``V Ta(V) <= L`` (a cubic, solved in
closed form), 3.64 m/s for a 15 m leg, 5.4 m/s for 27 m. The leg lasts

    T_leg = L / V + Ta(V).

Corners
-------
At a waypoint the next leg's S-curve starts while this one is still braking,
and the two are added (the autopilot's ``advance_target_along_track``). The
overlap ``O`` is the largest ``R`` (the time this leg has left when the next
starts) such that, at the turn's mid point ``s = R/2``, the blended target is
within ``radius`` (WPNAV_RADIUS) of the waypoint and its acceleration below
``corner_accel``:

    |D2(s) e2 - D1(s) e1| < radius,   |a2(s) e2 - a1(s) e1| < corner_accel,

where ``D(s)``, ``a(s)`` are the distance and acceleration a leg's profile
reaches ``s`` seconds after rest and ``e1``, ``e2`` the leg directions. ``R``
is at most the braking time of this leg and the accelerating time of the next
(collinear legs at the same peak speed blend seamlessly: a collinear waypoint
costs only through the speed cap of short legs). One fitted limit stands for
what the vehicle itself cannot follow (the autopilot slows the target,
``_track_scalar_dt``, when the vehicle lags, as it does in sharp turns): the
whole turn, from this leg's braking to the end of the next's acceleration,
changes the velocity by ``|V2 e2 - V1 e1|`` at no more than ``turn_accel`` on
average:

    Ta1 + Ta2 - O >= |V2 e2 - V1 e1| / turn_accel.

A leg that has to blend with both neighbours can start its second blend only
after its first turn's mid point: ``O_i <= T_leg_i - O_{i-1}/2``. In ``D(s)``
each raised-cosine jerk ramp is replaced by a step of jerk at its middle
(same speed and acceleration, position within ``J tj^3/48``), which makes the
mid-point conditions polynomials in ``s``.

Total
-----
    time = sum(T_leg) - sum(O) + overhead

``overhead`` (fitted) is what the autopilot spends besides the target's own
motion: the vehicle settling within WPNAV_RADIUS of the last waypoint, the
start of the first leg and the 2 Hz MISSION_CURRENT timing.

Data and fit
------------
Fitted (``benchmarks/fit_flight.py``) to the ArduPilot Copter SITL
measurements in ``tests/data/flight/ardupilot-copter-sitl.json`` (upstream
Copter of July 2025, WPNAV_ACCEL 2.5 m/s^2, WPNAV_JERK 1 m/s^3, WPNAV_RADIUS
2 m): only ``overhead`` and ``turn_accel`` are free, fitted on the 35 shapes
flown at 5 m/s. Everything else is the autopilot's parameters. Errors
(model - measured; the measurements are good to about 0.5 s):

=========================  =====  ========  =========
records                     n      max |e|   mean |e|
=========================  =====  ========  =========
shapes at 5 m/s (fit)       35     0.56 s    0.20 s
shapes at 3 m/s (held out)   8     0.78 s    0.42 s
shapes at 8 m/s (held out)   8     0.84 s    0.34 s
field missions (held out)   20     0.60 %    0.29 %
=========================  =====  ========  =========

Fitted values: ``overhead`` 1.28 s, ``turn_accel`` 1.59 m/s^2. Every shape
is within max(3 %, 0.5 s) of its measurement, every field
mission (from the take-off point through every NAV_WAYPOINT to the landing
point, 11 to 173 waypoints, 109 to 1511 s) within 1 %.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

from .errors import InputError

__all__ = ["AutopilotModel", "FlightModel"]


@runtime_checkable
class FlightModel(Protocol):
    """What every flight model gives: a mission's time, and the planners' surrogate of it.

    :func:`aerocover.cost.evaluate`, the sorties and the tours call
    :meth:`time`; :class:`aerocover.cost.CostModel` builds the planners'
    weights from :attr:`speed`, :meth:`turn_weights` and
    :meth:`waypoint_cost`. A model may also give ``leg_times(points_xy)``,
    the seconds of each leg (:meth:`AutopilotModel.leg_times`), which
    :class:`aerocover.terrain.TerrainFlight` uses where there is one.

    Examples
    --------
    >>> from aerocover.point_mass import PointMassModel
    >>> all(isinstance(m, FlightModel) for m in (AutopilotModel(), PointMassModel()))
    True
    """

    @property
    def name(self) -> str:
        """The model's name in :data:`aerocover.cost.FLIGHT_MODELS` (``arducopter``, ``point-mass``)."""

    @property
    def speed(self) -> float:
        """Cruise speed, m/s."""

    def time(self, points_xy: ArrayLike) -> float:
        """Seconds from rest at the first point through every point to rest at the last (``(n, 2)`` metres)."""

    def turn_weights(self, cell_size: tuple[float, float]) -> np.ndarray:
        """Surrogate seconds of a heading change of 0, 45, 90, 135 and 180 degrees on a grid of ``cell_size``."""

    def waypoint_cost(self, spacing_m: ArrayLike) -> np.ndarray | float:
        """Seconds each inner collinear waypoint adds in a run of waypoints ``spacing_m`` apart."""

#: Polylines of at most this many points are solved in plain Python, longer ones with numpy.
_SMALL = 64


@dataclass(frozen=True)
class AutopilotModel:
    """Flight-time model of ArduPilot Copter's S-curve waypoint navigation.

    Parameters
    ----------
    speed : float
        Cruise (WPNAV_SPEED or DO_CHANGE_SPEED) ground speed in m/s, default 5.
    accel : float
        Largest acceleration of a leg's profile, m/s^2: WPNAV_ACCEL, 2.5 in
        the SITL runs (the ArduPilot default).
    jerk : float
        Largest jerk of a leg's profile, m/s^3: WPNAV_JERK, 1 in the SITL runs.
    jerk_time : float
        Duration in s of each raised-cosine rise or fall of the jerk. The
        autopilot sets snap to ``jerk * pi / (2 * ATC_INPUT_TC) / 2``, so the
        jerk takes ``2 * ATC_INPUT_TC`` to build up: 0.3 s with the default
        ATC_INPUT_TC of 0.15 s.
    radius : float
        WPNAV_RADIUS in m (2): the turn's mid point must be this close to the
        waypoint before the next leg may start.
    corner_accel : float
        Largest acceleration at the turn's mid point, m/s^2: WPNAV_ACCEL_C,
        whose default 0 means twice WPNAV_ACCEL, 5.
    turn_accel : float
        Fitted: the mean acceleration in m/s^2 at which the vehicle changes
        velocity through a turn (from the start of braking on one leg to the
        end of accelerating on the next). It stands for the autopilot slowing
        its target when the vehicle lags in sharp turns; it binds only in
        turns of more than about 120 degrees. Fitted to the 5 m/s SITL shapes.
    overhead : float
        Fitted: seconds added once per flight (settling onto the last
        waypoint, starting the first leg). Fitted to the 5 m/s SITL shapes.
    """

    speed: float = 5.0
    accel: float = 2.5
    jerk: float = 1.0
    jerk_time: float = 0.3
    radius: float = 2.0
    corner_accel: float = 5.0
    turn_accel: float = 1.59
    overhead: float = 1.28

    name = "arducopter"

    def __post_init__(self):
        for f in fields(self):
            value = getattr(self, f.name)
            try:
                ok = math.isfinite(value) and value > 0
            except TypeError:
                ok = False
            if not ok:
                raise InputError(f"AutopilotModel.{f.name} must be a positive finite number, got {value!r}")
        # cruise profile, used for every leg long enough to reach cruise speed
        a, h, ta = self._profile_scalar(self.speed)
        object.__setattr__(self, "_cruise", (a, h, ta))
        object.__setattr__(self, "_cruise_len", self.speed * ta)

    # ------------------------------------------------------------------ legs
    def _profile_scalar(self, v: float) -> tuple[float, float, float]:
        """(peak acceleration, jerk-up duration h, acceleration duration Ta) to reach v from rest."""
        A, J, tj = self.accel, self.jerk, self.jerk_time
        vstar = A * tj + A * A / J
        if v <= vstar:
            a = J * (math.sqrt(tj * tj + 4.0 * v / J) - tj) / 2.0
            h = tj + a / J
            return a, h, 2.0 * h
        h = tj + A / J
        return A, h, 2.0 * h + (v - vstar) / A

    def _legs(self, length: np.ndarray):
        """Peak speed, peak accel, jerk-up time, accel time and duration of each leg."""
        A, J, tj, v = self.accel, self.jerk, self.jerk_time, self.speed
        a_c, h_c, ta_c = self._cruise
        n = length.shape[0]
        V = np.full(n, v)
        a = np.full(n, a_c)
        h = np.full(n, h_c)
        ta = np.full(n, ta_c)
        short = length < self._cruise_len
        if short.any():
            L = length[short]
            hs = tj + A / J
            lstar = 2.0 * A * hs * hs  # V* Ta(V*): shortest leg reaching V*
            # regime 1 (peak below V*): x = tj + a/J solves x^3 - tj x^2 - L/(2J) = 0
            p = -tj * tj / 3.0
            q = -2.0 * tj**3 / 27.0 - L / (2.0 * J)
            disc = np.sqrt(q * q / 4.0 + p**3 / 27.0)
            x = np.cbrt(-q / 2.0 + disc) + np.cbrt(-q / 2.0 - disc) + tj / 3.0
            a1 = J * (x - tj)
            V1 = a1 * x
            # regime 2 (peak above V*): V^2/A + V (2 hs - V*/A) - L = 0
            vstar = A * tj + A * A / J
            b = 2.0 * hs - vstar / A
            V2 = (-b + np.sqrt(b * b + 4.0 * L / A)) * A / 2.0
            hi = L > lstar
            V[short] = np.where(hi, V2, V1)
            a[short] = np.where(hi, A, a1)
            h[short] = np.where(hi, hs, x)
            ta[short] = np.where(hi, 2.0 * hs + (V2 - vstar) / A, 2.0 * x)
        duration = length / V + ta
        return V, a, h, ta, duration

    # ------------------------------------------------------------- corners
    def _reach(self, s, a, h):
        """Distance, speed and acceleration s seconds after rest (first half of a leg's acceleration)."""
        J, d = self.jerk, 0.5 * self.jerk_time
        se = h - 2.0 * d  # = a/J, end of the constant-jerk part (after the d shift)
        sig = np.clip(s - d, 0.0, None)
        cub = sig <= se
        sc = np.minimum(sig, se)
        tau = sig - sc
        ue = 0.5 * J * sc * sc
        acc = J * sc
        dist = J * sc**3 / 6.0 + ue * tau + 0.5 * acc * tau * tau
        speed = ue + acc * tau
        return dist, speed, acc, cub

    def _overlaps(self, V1, a1, h1, ta1, V2, a2, h2, ta2, cos_t, rmax):
        """Overlap O (s) of consecutive legs' S-curves at waypoints with heading cosine cos_t."""
        J, d, r = self.jerk, 0.5 * self.jerk_time, self.radius
        rmax = np.minimum(rmax, np.minimum(ta1, ta2))
        dv = np.sqrt(np.maximum(V1 * V1 + V2 * V2 - 2.0 * V1 * V2 * cos_t, 0.0))
        rmax = np.maximum(np.minimum(rmax, ta1 + ta2 - dv / self.turn_accel), 0.0)
        smax = 0.5 * rmax
        k = np.sqrt(np.maximum(2.0 - 2.0 * cos_t, 0.0))  # |e2 - e1|
        with np.errstate(divide="ignore"):
            # both legs in their constant-jerk part: D1 = D2 = J sig^3 / 6, a1 = a2 = J sig
            s_pos = d + np.cbrt(6.0 * r / (J * k))
            s_acc = d + self.corner_accel / (J * k)
        # a short leg leaves its constant-jerk part first: refine with Newton steps
        s = np.minimum(s_pos, smax)
        se_min = np.minimum(h1, h2) - d
        need = (s_pos < smax) & (s_pos > se_min)
        if need.any():
            ii = np.nonzero(need)[0]
            c, A1, H1, A2, H2 = cos_t[ii], a1[ii], h1[ii], a2[ii], h2[ii]
            x = s_pos[ii]
            hi = smax[ii]
            for _ in range(4):
                D1, u1, _, _ = self._reach(x, A1, H1)
                D2, u2, _, _ = self._reach(x, A2, H2)
                f = D1 * D1 + D2 * D2 - 2.0 * c * D1 * D2 - r * r
                df = 2.0 * (D1 * u1 + D2 * u2 - c * (u1 * D2 + D1 * u2))
                x = np.minimum(x - f / np.maximum(df, 1e-12), hi)
            s[ii] = np.maximum(x, se_min[ii])
        s = np.minimum(s, np.where(s_acc > 0, s_acc, smax))
        return np.clip(2.0 * s, 0.0, rmax)

    def _leg_scalar(self, L: float):
        """(V, a, h, Ta, duration) of one leg, as :meth:`_legs` does for arrays."""
        if L >= self._cruise_len:
            a, h, ta = self._cruise
            return self.speed, a, h, ta, L / self.speed + ta
        A, J, tj = self.accel, self.jerk, self.jerk_time
        hs = tj + A / J
        if L > 2.0 * A * hs * hs:
            vstar = A * tj + A * A / J
            b = 2.0 * hs - vstar / A
            V = (-b + math.sqrt(b * b + 4.0 * L / A)) * A / 2.0
            ta = 2.0 * hs + (V - vstar) / A
            return V, A, hs, ta, L / V + ta
        p = -tj * tj / 3.0
        q = -2.0 * tj**3 / 27.0 - L / (2.0 * J)
        disc = math.sqrt(q * q / 4.0 + p**3 / 27.0)
        u, w = -q / 2.0 + disc, -q / 2.0 - disc
        x = math.copysign(abs(u) ** (1 / 3), u) + math.copysign(abs(w) ** (1 / 3), w) + tj / 3.0
        a = J * (x - tj)
        V = a * x
        return V, a, x, 2.0 * x, L / V + 2.0 * x

    def _reach_scalar(self, s, a, h):
        J, d = self.jerk, 0.5 * self.jerk_time
        se = h - 2.0 * d
        sig = s - d
        if sig <= 0.0:
            return 0.0, 0.0
        if sig <= se:
            return J * sig**3 / 6.0, 0.5 * J * sig * sig
        tau = sig - se
        ue = 0.5 * J * se * se
        acc = J * se
        return J * se**3 / 6.0 + ue * tau + 0.5 * acc * tau * tau, ue + acc * tau

    def _overlap_scalar(self, l1, l2, c, rmax):
        """One junction's overlap, as :meth:`_overlaps` does for arrays."""
        V1, a1, h1, ta1, _ = l1
        V2, a2, h2, ta2, _ = l2
        J, d, r = self.jerk, 0.5 * self.jerk_time, self.radius
        rmax = min(rmax, ta1, ta2)
        dv = math.sqrt(max(V1 * V1 + V2 * V2 - 2.0 * V1 * V2 * c, 0.0))
        rmax = max(min(rmax, ta1 + ta2 - dv / self.turn_accel), 0.0)
        smax = 0.5 * rmax
        k = math.sqrt(max(2.0 - 2.0 * c, 0.0))
        if k <= 0.0:
            return rmax
        s_pos = d + (6.0 * r / (J * k)) ** (1 / 3)
        s_acc = d + self.corner_accel / (J * k)
        s = min(s_pos, smax)
        se_min = min(h1, h2) - d
        if se_min < s_pos < smax:
            x = s_pos
            for _ in range(4):
                D1, u1 = self._reach_scalar(x, a1, h1)
                D2, u2 = self._reach_scalar(x, a2, h2)
                f = D1 * D1 + D2 * D2 - 2.0 * c * D1 * D2 - r * r
                df = 2.0 * (D1 * u1 + D2 * u2 - c * (u1 * D2 + D1 * u2))
                x = min(x - f / max(df, 1e-12), smax)
            s = max(x, se_min)
        s = min(s, s_acc)
        return min(max(2.0 * s, 0.0), rmax)

    def _solve_small(self, p):
        """Pure-Python :meth:`_solve` for short polylines (less per-call overhead than numpy)."""
        legs = []
        dirs = []
        x0, y0 = p[0]
        for x1, y1 in p[1:]:
            dx, dy = x1 - x0, y1 - y0
            L = math.hypot(dx, dy)
            if L > 1e-9:
                legs.append(self._leg_scalar(L))
                dirs.append((dx / L, dy / L))
                x0, y0 = x1, y1
        if not legs:
            return None
        T = np.array([leg[4] for leg in legs])
        O = np.zeros(len(legs) - 1)
        prev = 0.0
        for i in range(len(legs) - 1):
            (ex, ey), (fx, fy) = dirs[i], dirs[i + 1]
            c = min(max(ex * fx + ey * fy, -1.0), 1.0)
            prev = self._overlap_scalar(legs[i], legs[i + 1], c, max(legs[i][4] - 0.5 * prev, 0.0))
            O[i] = prev
        return T, O

    def _solve(self, points_xy):
        if isinstance(points_xy, (list, tuple)) and len(points_xy) <= _SMALL:
            try:
                p = [(float(x), float(y)) for x, y in points_xy]
            except (TypeError, ValueError):
                raise InputError("points must be a sequence of (x, y) metres") from None
            if len(p) < 2:
                return None
            if not all(math.isfinite(x) and math.isfinite(y) for x, y in p):
                raise InputError("points must be finite")
            return self._solve_small(p)
        p = np.asarray(points_xy, dtype=float)
        if p.ndim != 2 or p.shape[1] != 2:
            raise InputError(f"points must be an (n, 2) array of x, y metres, got shape {p.shape}")
        if p.shape[0] < 2:
            return None
        if p.shape[0] <= _SMALL:
            if not np.isfinite(p).all():
                raise InputError("points must be finite")
            return self._solve_small(p.tolist())
        if not np.isfinite(p).all():
            raise InputError("points must be finite")
        d = p[1:] - p[:-1]
        L = np.hypot(d[:, 0], d[:, 1])
        keep = L > 1e-9
        if not keep.all():
            d, L = d[keep], L[keep]
        if L.shape[0] == 0:
            return None
        V, a, h, ta, T = self._legs(L)
        if L.shape[0] == 1:
            return T, np.zeros(0)
        e = d / L[:, None]
        cos_t = np.clip(np.einsum("ij,ij->i", e[:-1], e[1:]), -1.0, 1.0)
        O = self._overlaps(V[:-1], a[:-1], h[:-1], ta[:-1], V[1:], a[1:], h[1:], ta[1:], cos_t, T[:-1].copy())
        # a leg starts its second blend only after the first turn's mid point
        lim = T[1:-1] - 0.5 * O[:-1]
        if (O[1:] > lim).any():
            for i in range(1, O.shape[0]):
                O[i] = min(O[i], max(T[i] - 0.5 * O[i - 1], 0.0))
        return T, O

    # ------------------------------------------------------------- public
    def time(self, points_xy) -> float:
        """Seconds from rest at the first point through every point to rest at the last."""
        res = self._solve(points_xy)
        if res is None:
            return 0.0
        T, O = res
        return float(T.sum() - O.sum() + self.overhead)

    def leg_times(self, points_xy) -> np.ndarray:
        """Seconds of each leg (repeated points removed), summing to :meth:`time`.

        A leg owns its S-curve less half of each overlap with its neighbours
        (the autopilot switches legs at the turn's mid point); the overhead
        is split between the first and the last leg.
        """
        res = self._solve(points_xy)
        if res is None:
            return np.zeros(0)
        T, O = res
        out = T.copy()
        out[:-1] -= 0.5 * O
        out[1:] -= 0.5 * O
        out[0] += 0.5 * self.overhead
        out[-1] += 0.5 * self.overhead
        return out

    def corner_cost(self, angle_deg, leg_in_m=math.inf, leg_out_m=math.inf):
        """Seconds a corner of heading change ``angle_deg`` (0..180) adds over flying straight on.

        Between legs of the given lengths (infinite: both at cruise speed);
        accepts arrays. The cost is the overlap lost against a collinear
        waypoint between the same legs.
        """
        ang = np.asarray(angle_deg, dtype=float)
        if not np.isfinite(ang).all() or (ang < 0).any() or (ang > 180).any():
            raise InputError("corner angle must be between 0 and 180 degrees")
        lin, lout = float(leg_in_m), float(leg_out_m)
        if not (lin > 0 and lout > 0):
            raise InputError("corner legs must be longer than 0 m")
        legs = np.array([min(lin, 1e12), min(lout, 1e12)])
        V, a, h, ta, T = self._legs(legs)
        shape = ang.shape
        cs = np.cos(np.radians(np.concatenate([[0.0], ang.ravel()])))
        n = cs.shape[0]
        args = [np.full(n, x) for x in (V[0], a[0], h[0], ta[0], V[1], a[1], h[1], ta[1])]
        O = self._overlaps(*args, cs, np.full(n, T[0]))
        cost = O[0] - O[1:]
        return float(cost[0]) if shape == () else cost.reshape(shape)

    def waypoint_cost(self, spacing_m):
        """Seconds each intermediate collinear waypoint adds in a run of waypoints ``spacing_m`` apart.

        Collinear legs blend without loss at their own peak speed, so a
        waypoint costs only by capping that speed: ``spacing/V - spacing/speed``
        (0 once a leg can reach cruise speed). Accepts arrays.
        """
        s = np.asarray(spacing_m, dtype=float)
        if not np.isfinite(s).all() or (s <= 0).any():
            raise InputError("waypoint spacing must be a positive finite number of metres")
        V = self._legs(s.ravel())[0]
        cost = (s.ravel() / V - s.ravel() / self.speed).reshape(s.shape)
        return float(cost) if s.shape == () else cost

    def turn_weights(self, cell_size) -> np.ndarray:
        """Surrogate seconds of a heading change of 0, 45, 90, 135 and 180 degrees on a grid of ``cell_size``.

        The corner between long legs, and the speed cap of a leg one cell
        long (:meth:`waypoint_cost` of the shorter side): in a compact
        mission every turn is a waypoint, and coverage paths turn most
        often next to short legs.
        """
        corner = np.asarray(self.corner_cost(np.array([0.0, 45.0, 90.0, 135.0, 180.0])), dtype=float)
        short = float(self.waypoint_cost(min(float(c) for c in cell_size)))
        return corner + np.where(np.arange(5) > 0, short, 0.0)
