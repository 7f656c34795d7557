import numpy as np


@_jit
def affine_into(p, om, rows, n, x, xo, on, m, u, uo, out, oo):
    """``out[oo:oo + rows] = M x[xo:xo + n] + N u[uo:uo + m]``, with M
    (rows x n) and N (rows x m) stored in p from offsets om and on."""
    for i in range(rows):
        acc = 0.0
        for j in range(n):
            acc += p[om + i * n + j] * x[xo + j]
        for j in range(m):
            acc += p[on + i * m + j] * u[uo + j]
        out[oo + i] = acc


@_jit
def first_nonfinite(v):
    """Index of the first non-finite entry of v, or -1."""
    for k in range(v.size):
        if not np.isfinite(v[k]):
            return k
    return -1
