"""A kernel's functions on whole arrays at offsets (flc_blocks)."""


@_jit
def out(t, x, w, p, y, xa, xb, ua, ub, pa, pb, ya, yb):
    _out(t, x[xa:xb], w[ua:ub], p[pa:pb], y[ya:yb])


@_jit
def upd(t, x, w, p, dx, xa, xb, ua, ub, pa, pb, da, db):
    _upd(t, x[xa:xb], w[ua:ub], p[pa:pb], dx[da:db])


@_jit
def both(t, x, w, p, y, dx, xa, xb, ua, ub, pa, pb, ya, yb):
    _both(t, x[xa:xb], w[ua:ub], p[pa:pb], y[ya:yb], dx[xa:xb])
