/* flc_sldo_loop.c: flc_sldo's API on double arrays, for Python
   (flc_blocks.c_in_the_loop); not needed on the target. */
#include "flc_sldo.h"

int flc_sldo_loop_output(const double *x, const double *p, const double *meas,
                    double *out)
{
    flc_sldo_state s;
    flc_sldo_params q;
    double m[2], f[1], o[12];
    int i, code;
    for (i = 0; i < 39; ++i) s.x[i] = (double)x[i];
    for (i = 0; i < 2; ++i) m[i] = 0;
    for (i = 0; i < 1; ++i) f[i] = 0;
    for (i = 0; i < 2; ++i) m[i] = (double)meas[i];
    (void)f; (void)o;
    q.l1 = (double)p[0];
    q.l2 = (double)p[1];
    q.wf = (double)p[2];
    q.zeta = (double)p[3];
    q.eta = (double)p[4];
    q.alpha = (double)p[5];
    q.sgn_delta = (double)p[6];
    q.k1 = (double)p[7];
    q.k2 = (double)p[8];
    code = flc_sldo_output(&s, &q, m, o);
    for (i = 0; i < 12; ++i) out[i] = (double)o[i];
    return code;
}

int flc_sldo_loop_update(double *x, const double *p, const double *meas,
                    const double *fed)
{
    flc_sldo_state s;
    flc_sldo_params q;
    double m[2], f[1], o[12];
    int i, code;
    for (i = 0; i < 39; ++i) s.x[i] = (double)x[i];
    for (i = 0; i < 2; ++i) m[i] = 0;
    for (i = 0; i < 1; ++i) f[i] = 0;
    for (i = 0; i < 2; ++i) m[i] = (double)meas[i];
    (void)f; (void)o;
    q.l1 = (double)p[0];
    q.l2 = (double)p[1];
    q.wf = (double)p[2];
    q.zeta = (double)p[3];
    q.eta = (double)p[4];
    q.alpha = (double)p[5];
    q.sgn_delta = (double)p[6];
    q.k1 = (double)p[7];
    q.k2 = (double)p[8];
    for (i = 0; i < 1; ++i) f[i] = (double)fed[i];
    code = flc_sldo_update(&s, &q, m, f);
    for (i = 0; i < 39; ++i) x[i] = (double)s.x[i];
    return code;
}
