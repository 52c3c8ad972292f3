"""Planar geometry for the kinematic world.

* the exact differential-drive arc of one body (:func:`arc_pose`, Python floats: a
  world steps a handful of bodies);
* time of first contact of discs moving on straight chords against static segments
  and discs (:func:`toi_segments`, :func:`toi_discs`) and against each other
  (:func:`toi_pairs`), vectorized over every body and obstacle at once; these are exact
  for linear motion, so no contact is ever missed, however fast a body moves;
* the nearest point of segments and discs inside a sensor's cone (:func:`cone_distance`,
  Python floats: eight sensors against a handful of bodies), the exact reading of a
  cone-shaped proximity sensor, which no ray sampling can miss.

Times of impact are fractions ``tau`` of a chord in ``[0, 1]``; ``inf`` means no
contact. A body already touching another counts as a contact at ``tau = 0`` only when
it moves further in, so a body at contact can always back or slide away.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["arc_pose", "wrap", "toi_discs", "toi_segments", "toi_pairs", "cone_distance"]

_EPS = 1e-12


def arc_pose(x: float, y: float, heading: float, v: float, omega: float, t: float) -> tuple[float, float, float]:
    """Pose after driving ``t`` seconds at linear speed ``v`` and turn rate ``omega``.

    The exact arc, written through the chord (length ``v t sin(h) / h`` with
    ``h = omega t / 2``, along the mean heading) so it stays well conditioned as
    ``omega -> 0``. The heading is not wrapped (see :func:`wrap`).
    """
    half = omega * t / 2.0
    chord = v * t * (math.sin(half) / half if half != 0.0 else 1.0)
    mid = heading + half
    return x + chord * math.cos(mid), y + chord * math.sin(mid), heading + 2.0 * half


def wrap(angle: float) -> float:
    """``angle`` in ``(-pi, pi]``."""
    return math.atan2(math.sin(angle), math.cos(angle))


# -- times of impact ----------------------------------------------------------------


def _toi_quadratic(q: np.ndarray, e: np.ndarray, R: np.ndarray) -> np.ndarray:
    """First ``tau in [0, 1]`` with ``|q + tau e| = R`` while approaching; ``inf`` if none.

    ``q`` and ``e`` are ``(..., 2)`` relative position and displacement, ``R`` ``(...)``.
    """
    a = (e * e).sum(-1)
    b = 2.0 * (q * e).sum(-1)
    c = (q * q).sum(-1) - R * R
    disc = b * b - 4.0 * a * c
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = (-b - np.sqrt(np.maximum(disc, 0.0))) / (2.0 * a)
    approaching = b < 0.0
    tau = np.where(c <= 0.0, 0.0, tau)
    hit = approaching & (disc >= 0.0) & (tau <= 1.0)
    return np.where(hit, np.maximum(tau, 0.0), np.inf)


def toi_discs(p: np.ndarray, d: np.ndarray, r: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Discs at ``p (B, 2)`` with radii ``r (B,)`` moving by ``d (B, 2)`` against static
    discs: ``(B, K)`` fractions of the chord at first contact."""
    if len(centers) == 0:
        return np.full((len(p), 0), np.inf)
    q = p[:, None, :] - centers[None, :, :]
    e = np.broadcast_to(d[:, None, :], q.shape)
    return _toi_quadratic(q, e, r[:, None] + radii[None, :])


def toi_segments(p: np.ndarray, d: np.ndarray, r: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Moving discs against static segments (capsules of radius ``r``): ``(B, S)``."""
    if len(a) == 0:
        return np.full((len(p), 0), np.inf)
    e = b - a
    length = np.maximum(np.hypot(e[:, 0], e[:, 1]), _EPS)
    u = e / length[:, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    w = p[:, None, :] - a[None, :, :]                    # (B, S, 2)
    s0 = (w * n[None]).sum(-1)                           # signed distance to the line
    sd = (d[:, None, :] * n[None]).sum(-1)
    sign = np.where(s0 >= 0.0, 1.0, -1.0)
    sigma0, sigmad = sign * s0, sign * sd                # distance on the body's side, its rate
    R = r[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = np.where(sigma0 <= R, 0.0, (sigma0 - R) / -sigmad)
        along = (w * u[None]).sum(-1) + tau * (d[:, None, :] * u[None]).sum(-1)
    ok = (sigmad < 0.0) & (tau <= 1.0) & (along >= 0.0) & (along <= length[None, :])
    interior = np.where(ok, tau, np.inf)
    ends = np.concatenate([a, b], axis=0)
    zero = np.zeros(len(ends))
    t_ends = toi_discs(p, d, r, ends, zero)
    S = len(a)
    return np.minimum(interior, np.minimum(t_ends[:, :S], t_ends[:, S:]))


def toi_pairs(p: np.ndarray, d: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Moving discs against each other: symmetric ``(B, B)``, ``inf`` on the diagonal."""
    q = p[:, None, :] - p[None, :, :]
    e = d[:, None, :] - d[None, :, :]
    tau = _toi_quadratic(q, e, r[:, None] + r[None, :])
    np.fill_diagonal(tau, np.inf)
    return tau


#: m: how far outside a cone's edge a point still counts as on it (rounding)
_CONE_EDGE = 1e-12


def _ray_disc(px: float, py: float, c: float, s: float, cx: float, cy: float, r: float) -> float:
    """Distance along the ray from ``p`` along ``(c, s)`` to the disc; ``inf`` if it misses."""
    qx, qy = px - cx, py - cy
    b = qx * c + qy * s
    disc = b * b - (qx * qx + qy * qy - r * r)
    if disc < 0.0:
        return math.inf
    hit = -b - math.sqrt(disc)
    return hit if hit >= 0.0 else (0.0 if -b + math.sqrt(disc) >= 0.0 else math.inf)


def cone_distance(px: float, py: float, axis: float, half_angle: float,
                  segments: "list[tuple[float, float, float, float]]",
                  discs: "list[tuple[float, float, float]]") -> float:
    """Distance from the apex ``p`` to the nearest point of any segment ``(ax, ay, bx, by)``
    or disc ``(cx, cy, r)`` inside the cone ``|angle - axis| <= half_angle`` (radians, at
    most pi/2); ``inf`` when nothing lies in it. An apex inside a disc gives 0.

    A segment is clipped to the cone's two half-planes (the cone is their intersection,
    convex) and the distance to what is left is the point-to-segment distance. For a
    disc, the nearest point lies on the line to its centre when that direction is inside
    the cone, else (the distance being convex) on one of the cone's two edges.
    """
    cos, sin = math.cos, math.sin
    ux, uy = cos(axis), sin(axis)
    lo, hi = axis - half_angle, axis + half_angle
    # inward normals of the edges at axis - half and axis + half
    n1x, n1y = -sin(lo), cos(lo)
    n2x, n2y = sin(hi), -cos(hi)
    cos_half = cos(half_angle)
    best = math.inf
    for ax, ay, bx, by in segments:
        wx, wy = ax - px, ay - py
        ex, ey = bx - ax, by - ay
        t0, t1 = 0.0, 1.0
        for nx, ny in ((n1x, n1y), (n2x, n2y)):
            # the half-plane's value at t (linear in t), kept where >= -_CONE_EDGE: a
            # segment lying along the cone's edge is in it, rounding either way
            f0 = nx * wx + ny * wy + _CONE_EDGE
            df = nx * ex + ny * ey
            if df == 0.0:
                if f0 < 0.0:
                    t0, t1 = 1.0, 0.0
                continue
            t = -f0 / df
            if df > 0.0:
                t0 = max(t0, t)
            else:
                t1 = min(t1, t)
        if t0 > t1:
            continue
        # also in front of the apex (for a half-angle of pi/2 the two half-planes coincide)
        ee = ex * ex + ey * ey
        t = min(max(-(wx * ex + wy * ey) / ee, t0), t1) if ee > 0.0 else t0
        qx, qy = wx + t * ex, wy + t * ey
        if qx * ux + qy * uy < -1e-12:
            continue
        d = math.hypot(qx, qy)
        if d < best:
            best = d
    for cx, cy, r in discs:
        dx, dy = cx - px, cy - py
        centre = math.hypot(dx, dy)
        if centre <= r:
            return 0.0
        if dx * ux + dy * uy >= cos_half * centre:
            d = centre - r
        else:
            d = min(_ray_disc(px, py, cos(lo), sin(lo), cx, cy, r), _ray_disc(px, py, cos(hi), sin(hi), cx, cy, r))
        if d < best:
            best = d
    return best
