"""Small dense matrices in plain Python floats: the same bits on every CPU (no rclpy, no BLAS).

numpy hands matrix products, solves and eigenvalues to OpenBLAS and LAPACK, which pick
a kernel per CPU (SSE3, AVX2, AVX-512, ...), so the last bits of a result depend on the
host; and in a closed loop quantised by a 0.5 um encoder one flipped count changes the
rest of a run.  The cores' designs -- pole placement, the estimators' stability checks,
the exact zero-order hold of the plant's linear sub-models -- need a few 2x2 to 4x4
matrices, once, at construction.  Done here with IEEE double operations in a fixed
order (CPython never fuses a * b + c into one rounding), they give identical bits on
every x86-64 host and with every OpenBLAS kernel.

Matrices are sequences of rows (lists or tuples of floats); results are lists of lists.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence

Matrix = list[list[float]]
Vector = list[float]


def as_matrix(rows: Iterable[Iterable[float]]) -> Matrix:
    """A copy as a list of float rows (accepts numpy arrays); raises ValueError if ragged."""
    matrix = [[float(value) for value in row] for row in rows]
    if any(len(row) != len(matrix[0]) for row in matrix):
        raise ValueError('matrix rows must have equal lengths')
    return matrix


def identity(n: int) -> Matrix:
    """The n x n identity."""
    return [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]


def transpose(a: Sequence[Sequence[float]]) -> Matrix:
    """The transpose."""
    return [list(column) for column in zip(*a)]


def matmul(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]]) -> Matrix:
    """The product a b, each entry summed left to right."""
    columns = transpose(b)
    return [[_dot(row, column) for column in columns] for row in a]


def matvec(a: Sequence[Sequence[float]], x: Sequence[float]) -> Vector:
    """The product a x."""
    return [_dot(row, x) for row in a]


def vecmat(x: Sequence[float], a: Sequence[Sequence[float]]) -> Vector:
    """The row-vector product x a."""
    return [_dot(x, column) for column in transpose(a)]


def _dot(x: Sequence[float], y: Sequence[float]) -> float:
    total = 0.0
    for u, v in zip(x, y):
        total += u * v
    return total


def add(a: Sequence[Sequence[float]], b: Sequence[Sequence[float]], scale: float = 1.0) -> Matrix:
    """a + scale * b."""
    return [[u + scale * v for u, v in zip(row_a, row_b)] for row_a, row_b in zip(a, b)]


def norm_1(a: Sequence[Sequence[float]]) -> float:
    """The largest absolute column sum."""
    return max(sum(abs(value) for value in column) for column in zip(*a))


def solve(a: Sequence[Sequence[float]], b: Sequence[float]) -> Vector:
    """x with a x = b, by Gaussian elimination with partial pivoting.

    Raises ValueError if a is singular (a zero pivot).
    """
    n = len(a)
    rows = [[float(v) for v in row] + [float(rhs)] for row, rhs in zip(a, b)]
    for column in range(n):
        pivot = max(range(column, n), key=lambda r: abs(rows[r][column]))
        if rows[pivot][column] == 0.0:
            raise ValueError('singular matrix')
        rows[column], rows[pivot] = rows[pivot], rows[column]
        head = rows[column]
        for r in range(column + 1, n):
            factor = rows[r][column] / head[column]
            if factor != 0.0:
                rows[r] = [u - factor * v for u, v in zip(rows[r], head)]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        row = rows[r]
        total = row[n]
        for c in range(r + 1, n):
            total -= row[c] * x[c]
        x[r] = total / row[r]
    return x


def inverse(a: Sequence[Sequence[float]]) -> Matrix:
    """a^-1, a column at a time by solve(); raises ValueError if a is singular."""
    columns = [solve(a, unit) for unit in identity(len(a))]
    return transpose(columns)


def rank(a: Sequence[Sequence[float]], tolerance: float) -> int:
    """Numerical rank: pivots of Gaussian elimination with full pivoting above tolerance
    (meaningful when the columns are scaled to comparable norms)."""
    rows = as_matrix(a)
    n_rows, n_columns = len(rows), len(rows[0]) if rows else 0
    found = 0
    for _ in range(min(n_rows, n_columns)):
        candidates = [
            (abs(rows[r][c]), r, c) for r in range(found, n_rows) for c in range(found, n_columns)
        ]
        size, r, c = max(candidates)
        if size <= tolerance:
            break
        rows[found], rows[r] = rows[r], rows[found]
        for row in rows:
            row[found], row[c] = row[c], row[found]
        head = rows[found]
        for k in range(found + 1, n_rows):
            factor = rows[k][found] / head[found]
            rows[k] = [u - factor * v for u, v in zip(rows[k], head)]
        found += 1
    return found


def expm(a: Sequence[Sequence[float]]) -> Matrix:
    """The matrix exponential e^a, by scaling and squaring of the Taylor series.

    a is scaled by 2^-s to a 1-norm below 1/2, where the series converges to rounding
    within 30 terms, and the result squared s times.
    """
    matrix = as_matrix(a)
    n = len(matrix)
    size = norm_1(matrix) if n else 0.0
    squarings = max(0, math.frexp(size)[1] + 1) if size > 0.0 else 0
    scaled = [[value * 2.0**-squarings for value in row] for row in matrix]
    result, term = identity(n), identity(n)
    for k in range(1, 30):
        term = [[value / k for value in row] for row in matmul(term, scaled)]
        result = add(result, term)
        if norm_1(term) <= 1e-17 * norm_1(result):
            break
    for _ in range(squarings):
        result = matmul(result, result)
    return result


def polynomial_from_roots(roots: Sequence[float]) -> Vector:
    """Coefficients [1, c1, ..., cn] of prod (z - r_i), highest power first (real roots)."""
    coefficients = [1.0]
    for root in roots:
        coefficients = [
            u - float(root) * v for u, v in zip(coefficients + [0.0], [0.0] + coefficients)
        ]
    return coefficients


def characteristic_polynomial(a: Sequence[Sequence[float]]) -> Vector:
    """Coefficients [1, c1, ..., cn] of det(z I - a), by the Faddeev-LeVerrier recursion."""
    matrix = as_matrix(a)
    n = len(matrix)
    coefficients = [1.0]
    m = [[0.0] * n for _ in range(n)]
    for k in range(1, n + 1):
        m = add(matmul(matrix, m), identity(n), coefficients[-1])
        product = matmul(matrix, m)
        coefficients.append(-sum(product[i][i] for i in range(n)) / k)
    return coefficients


def schur_stable(coefficients: Sequence[float]) -> bool:
    """True when every root of the polynomial (highest power first) lies strictly inside
    the unit circle: the Schur-Cohn-Jury recursion."""
    a = [float(c) for c in coefficients]
    while a and a[0] == 0.0:
        a.pop(0)
    if not a:
        raise ValueError('the zero polynomial has no roots to test')
    while len(a) > 1:
        reflection = a[-1] / a[0]
        if not abs(reflection) < 1.0:
            return False
        n = len(a) - 1
        a = [a[i] - reflection * a[n - i] for i in range(n)]
    return True


def spectral_radius(a: Sequence[Sequence[float]]) -> float:
    """Largest eigenvalue magnitude of a square matrix.

    The smallest r for which the characteristic polynomial p(r z) is Schur stable,
    found by bisection.  About 1e-12 relative for a simple eigenvalue; a repeated one
    (a Jordan block) splits by the rounding of the coefficients, to about 1e-5.
    """
    coefficients = characteristic_polynomial(a)
    n = len(coefficients) - 1
    if n == 0:
        return 0.0

    def inside(radius: float) -> bool:
        return schur_stable([c / radius**i for i, c in enumerate(coefficients)])

    high = 1.0 + max(abs(c) for c in coefficients[1:])  # Cauchy's bound on the roots
    if high == 1.0:
        return 0.0
    low = 0.0
    for _ in range(200):
        middle = 0.5 * (low + high)
        if middle in (low, high) or high - low <= 1e-13 * high:
            break
        if inside(middle):
            high = middle
        else:
            low = middle
    return high
