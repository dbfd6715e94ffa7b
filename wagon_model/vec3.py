"""Allocation-free 3-vector helpers for the compiled force elements (tuples live in registers)."""
from railwear.contact._kernel import kernel


@kernel(inline="always")
def mv(R, x0, x1, x2):
    """R·x for a (3, 3) array R."""
    return (R[0, 0] * x0 + R[0, 1] * x1 + R[0, 2] * x2,
            R[1, 0] * x0 + R[1, 1] * x1 + R[1, 2] * x2,
            R[2, 0] * x0 + R[2, 1] * x1 + R[2, 2] * x2)


@kernel(inline="always")
def mtv(R, x0, x1, x2):
    """Rᵀ·x for a (3, 3) array R."""
    return (R[0, 0] * x0 + R[1, 0] * x1 + R[2, 0] * x2,
            R[0, 1] * x0 + R[1, 1] * x1 + R[2, 1] * x2,
            R[0, 2] * x0 + R[1, 2] * x1 + R[2, 2] * x2)


@kernel(inline="always")
def cross(a0, a1, a2, b0, b1, b2):
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)


@kernel(inline="always")
def dot(a0, a1, a2, b0, b1, b2):
    return a0 * b0 + a1 * b1 + a2 * b2


@kernel(inline="always")
def mvi(A, i, x0, x1, x2):
    """A[i]·x for a stack of (3, 3) matrices A (no view of A[i] is made)."""
    return (A[i, 0, 0] * x0 + A[i, 0, 1] * x1 + A[i, 0, 2] * x2,
            A[i, 1, 0] * x0 + A[i, 1, 1] * x1 + A[i, 1, 2] * x2,
            A[i, 2, 0] * x0 + A[i, 2, 1] * x1 + A[i, 2, 2] * x2)


@kernel(inline="always")
def mtvi(A, i, x0, x1, x2):
    """A[i]ᵀ·x for a stack of (3, 3) matrices A (no view of A[i] is made)."""
    return (A[i, 0, 0] * x0 + A[i, 1, 0] * x1 + A[i, 2, 0] * x2,
            A[i, 0, 1] * x0 + A[i, 1, 1] * x1 + A[i, 2, 1] * x2,
            A[i, 0, 2] * x0 + A[i, 1, 2] * x1 + A[i, 2, 2] * x2)
