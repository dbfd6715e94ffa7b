"""Rotations of the Exudyn rigid-body nodes (rotation vector, ``NodeRigidBodyRotVecLG``) as
compiled helpers: Rodrigues' formula and its inverse, a small rotation about a local axis (the
finite-difference Jacobians), and a node's pose from its coordinates.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from railwear.contact._kernel import kernel

@kernel
def rotation_into(R, v0, v1, v2):
    """Rotation matrix of the rotation vector (v0, v1, v2) (Rodrigues) into the (3, 3) array R."""
    th = math.sqrt(v0 * v0 + v1 * v1 + v2 * v2)
    if th < 1e-12:
        R[0, 0], R[0, 1], R[0, 2] = 1.0, -v2, v1
        R[1, 0], R[1, 1], R[1, 2] = v2, 1.0, -v0
        R[2, 0], R[2, 1], R[2, 2] = -v1, v0, 1.0
        return
    k0, k1, k2 = v0 / th, v1 / th, v2 / th
    c, s = math.cos(th), math.sin(th)
    C = 1.0 - c
    R[0, 0] = c + k0 * k0 * C
    R[0, 1] = k0 * k1 * C - k2 * s
    R[0, 2] = k0 * k2 * C + k1 * s
    R[1, 0] = k1 * k0 * C + k2 * s
    R[1, 1] = c + k1 * k1 * C
    R[1, 2] = k1 * k2 * C - k0 * s
    R[2, 0] = k2 * k0 * C - k1 * s
    R[2, 1] = k2 * k1 * C + k0 * s
    R[2, 2] = c + k2 * k2 * C


@njit(cache=True)
def rotation_matrix(v0, v1, v2):
    """Rotation matrix of the rotation vector (v0, v1, v2) (Rodrigues), a new (3, 3) array."""
    R = np.empty((3, 3))
    rotation_into(R, v0, v1, v2)
    return R



@kernel
def node_pose(q, qt, qref, i, p, v, wl, R):
    """Position p, velocity v, local angular velocity wl and rotation matrix R of node i
    (6-coordinate blocks of q, q̇ plus reference)."""
    o = 6 * i
    for j in range(3):
        p[j] = qref[o + j] + q[o + j]
        v[j] = qt[o + j]
        wl[j] = qt[o + 3 + j]
    rotation_into(R, qref[o + 3] + q[o + 3], qref[o + 4] + q[o + 4], qref[o + 5] + q[o + 5])



@kernel
def local_rotation_into(R, j, eps, out):
    """R·exp(eps·ẽ_j) into ``out`` (not R itself): the rotation R followed by a small rotation
    about its local axis j."""
    c, s = math.cos(eps), math.sin(eps)
    a, b = (j + 1) % 3, (j + 2) % 3
    for r in range(3):      # columns a, b of R·E with E the rotation by eps about axis j
        out[r, j] = R[r, j]
        out[r, a] = c * R[r, a] + s * R[r, b]
        out[r, b] = -s * R[r, a] + c * R[r, b]


@kernel
def rotation_vector(R):
    """Rotation vector of the rotation matrix R (inverse of :func:`rotation_matrix`, |v| ≤ π)."""
    c = 0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0)
    c = max(-1.0, min(1.0, c))
    th = math.acos(c)
    if th < 1e-8:
        return 0.5 * (R[2, 1] - R[1, 2]), 0.5 * (R[0, 2] - R[2, 0]), 0.5 * (R[1, 0] - R[0, 1])
    if th < math.pi - 1e-4:
        f = th / (2.0 * math.sin(th))
        return f * (R[2, 1] - R[1, 2]), f * (R[0, 2] - R[2, 0]), f * (R[1, 0] - R[0, 1])
    # near π: axis from the symmetric part, signs from the largest component
    k0 = math.sqrt(max(0.0, 0.5 * (R[0, 0] + 1.0)))
    k1 = math.sqrt(max(0.0, 0.5 * (R[1, 1] + 1.0)))
    k2 = math.sqrt(max(0.0, 0.5 * (R[2, 2] + 1.0)))
    if k0 >= k1 and k0 >= k2:
        k1 = math.copysign(k1, R[0, 1] + R[1, 0])
        k2 = math.copysign(k2, R[0, 2] + R[2, 0])
    elif k1 >= k2:
        k0 = math.copysign(k0, R[0, 1] + R[1, 0])
        k2 = math.copysign(k2, R[1, 2] + R[2, 1])
    else:
        k0 = math.copysign(k0, R[0, 2] + R[2, 0])
        k1 = math.copysign(k1, R[1, 2] + R[2, 1])
    n = math.sqrt(k0 * k0 + k1 * k1 + k2 * k2)
    return th * k0 / n, th * k1 / n, th * k2 / n
