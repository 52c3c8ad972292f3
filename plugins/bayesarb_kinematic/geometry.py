"""Vectorized planar geometry for the kinematic world (numpy only).

Three kinds of query, each over many bodies at once:

* ray casts against segments and discs (:func:`ray_segments`, :func:`ray_discs`);
* time of first contact of discs moving on straight chords against static segments
  and discs (:func:`toi_segments`, :func:`toi_discs`) and against each other
  (:func:`toi_pairs`); these are exact for linear motion, so no contact is ever
  missed, however fast a body moves;
* the exact differential-drive arc (:func:`arc_pose`).

Times of impact are fractions ``tau`` of a chord in ``[0, 1]``; ``inf`` means no
contact. A body already touching another counts as a contact at ``tau = 0`` only when
it moves further in, so a body at contact can always back or slide away.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "arc_pose",
    "ray_segments",
    "ray_discs",
    "toi_discs",
    "toi_segments",
    "toi_pairs",
    "point_segment_distance",
]

_EPS = 1e-12


def arc_pose(x: np.ndarray, y: np.ndarray, heading: np.ndarray, v: np.ndarray, omega: np.ndarray,
             t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pose after driving ``t`` seconds at linear speed ``v`` and turn rate ``omega``.

    The exact arc, written through the chord (length ``v t sinc(omega t / 2)`` along the
    mean heading) so it stays well conditioned as ``omega -> 0``.
    """
    half = omega * t / 2.0
    chord = v * t * np.sinc(half / np.pi)  # np.sinc(x) = sin(pi x) / (pi x)
    mid = heading + half
    return x + chord * np.cos(mid), y + chord * np.sin(mid), heading + 2.0 * half


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p (n, 2)`` to segments ``a, b (m, 2)``: shape ``(n, m)``."""
    e = b - a
    L2 = np.maximum((e * e).sum(-1), _EPS)
    q = p[:, None, :] - a[None, :, :]
    t = np.minimum(np.maximum((q * e[None]).sum(-1) / L2, 0.0), 1.0)
    closest = a[None] + t[..., None] * e[None]
    return np.hypot(p[:, None, 0] - closest[..., 0], p[:, None, 1] - closest[..., 1])


# -- rays ---------------------------------------------------------------------------


def ray_segments(origins: np.ndarray, dirs: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance along unit rays to segments: ``(n, m)``, ``inf`` where a ray misses."""
    if len(a) == 0:
        return np.full((len(origins), 0), np.inf)
    e = b - a                                           # (m, 2)
    denom = dirs[:, None, 0] * e[None, :, 1] - dirs[:, None, 1] * e[None, :, 0]  # cross(u, e)
    w = a[None, :, :] - origins[:, None, :]             # (n, m, 2)
    cross_we = w[..., 0] * e[None, :, 1] - w[..., 1] * e[None, :, 0]
    cross_wu = w[..., 0] * dirs[:, None, 1] - w[..., 1] * dirs[:, None, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        s = cross_we / denom
        t = cross_wu / denom
    ok = (np.abs(denom) > _EPS) & (s >= 0.0) & (t >= 0.0) & (t <= 1.0)
    return np.where(ok, s, np.inf)


def ray_discs(origins: np.ndarray, dirs: np.ndarray, centers: np.ndarray, radii: np.ndarray) -> np.ndarray:
    """Distance along unit rays to discs: ``(n, k)``; 0 for an origin inside a disc."""
    if len(centers) == 0:
        return np.full((len(origins), 0), np.inf)
    q = origins[:, None, :] - centers[None, :, :]       # (n, k, 2)
    b = q[..., 0] * dirs[:, None, 0] + q[..., 1] * dirs[:, None, 1]
    c = (q * q).sum(-1) - radii[None, :] ** 2
    disc = b * b - c
    s = -b - np.sqrt(np.maximum(disc, 0.0))
    out = np.where((disc >= 0.0) & (s >= 0.0), s, np.inf)
    return np.where(c <= 0.0, 0.0, out)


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
