/* flc_sldo.h: the controller side of 'flc-sldo' as C99, exported by flc_blocks.
 *
 * Sample rate 1000 Hz: each sample, 1 RK4 step(s) of h = 0.001 s,
 * inputs held, per block (flc_blocks.discretize), as the sampled loop runs it.
 * Precision: double (double).  Needs only <math.h>; no globals, no heap.
 *
 * Build (harness): cc -std=c99 -Wall -Wextra -Werror -pedantic -O2 -o flc_sldo_main main.c flc_sldo.c -lm
 * Build (library): cc -std=c99 -O2 -c flc_sldo.c
 *
 * States:
 *   x[0]  obs_bndo_p
 *   x[1]  obs_diff_z
 *   x[2]  obs_diff_zdot
 *   x[3]  obs_t2nfs_r1_lo[0]
 *   x[4]  obs_t2nfs_r1_lo[1]
 *   x[5]  obs_t2nfs_r1_lo[2]
 *   x[6]  obs_t2nfs_r1_up[0]
 *   x[7]  obs_t2nfs_r1_up[1]
 *   x[8]  obs_t2nfs_r1_up[2]
 *   x[9]  obs_t2nfs_r2_lo[0]
 *   x[10]  obs_t2nfs_r2_lo[1]
 *   x[11]  obs_t2nfs_r2_lo[2]
 *   x[12]  obs_t2nfs_r2_up[0]
 *   x[13]  obs_t2nfs_r2_up[1]
 *   x[14]  obs_t2nfs_r2_up[2]
 *   x[15]  obs_t2nfs_sigma1_lo[0]
 *   x[16]  obs_t2nfs_sigma1_lo[1]
 *   x[17]  obs_t2nfs_sigma1_lo[2]
 *   x[18]  obs_t2nfs_sigma1_up[0]
 *   x[19]  obs_t2nfs_sigma1_up[1]
 *   x[20]  obs_t2nfs_sigma1_up[2]
 *   x[21]  obs_t2nfs_sigma2_lo[0]
 *   x[22]  obs_t2nfs_sigma2_lo[1]
 *   x[23]  obs_t2nfs_sigma2_lo[2]
 *   x[24]  obs_t2nfs_sigma2_up[0]
 *   x[25]  obs_t2nfs_sigma2_up[1]
 *   x[26]  obs_t2nfs_sigma2_up[2]
 *   x[27]  obs_t2nfs_f[0,0]
 *   x[28]  obs_t2nfs_f[0,1]
 *   x[29]  obs_t2nfs_f[0,2]
 *   x[30]  obs_t2nfs_f[1,0]
 *   x[31]  obs_t2nfs_f[1,1]
 *   x[32]  obs_t2nfs_f[1,2]
 *   x[33]  obs_t2nfs_f[2,0]
 *   x[34]  obs_t2nfs_f[2,1]
 *   x[35]  obs_t2nfs_f[2,2]
 *   x[36]  obs_t2nfs_q
 *   x[37]  obs_t2nfs_guard_time
 *   x[38]  obs_int_dhat
 * Measurements (meas[], 2): x1, x2
 * Fed back (fed[], 1): u  (step() takes each equal to u)
 * Outputs (out[], 12): u, dhat, dhat_rate, tau_c, tau_n, s, q, xi1, xi2, dhat_bn, guard, guard_time
 * Error codes (int returned; 0 = ok):
 *   1  FloatingPointError: b(x) vanishes or changes sign (b(x)/b(0) < 1e-06, b(0) = 1) in u = -(a(x) + nu)/b(x); x1, x2, b = (block 'ctrl', flc_blocks/controllers.py:93)
 *   2  a non-finite output or state
 */
#ifndef FLC_SLDO_H
#define FLC_SLDO_H

typedef double flc_sldo_real;

#define FLC_SLDO_NX 39
#define FLC_SLDO_NMEAS 2
#define FLC_SLDO_NFED 1
#define FLC_SLDO_NOUT 12
#define FLC_SLDO_ORDER 2
#define FLC_SLDO_SUBSTEPS 1
#define FLC_SLDO_H_STEP 0.001
#define FLC_SLDO_ERR_NONFINITE 2

#define FLC_SLDO_OUT_U 0
#define FLC_SLDO_OUT_DHAT 1
#define FLC_SLDO_OUT_DHAT_RATE 2
#define FLC_SLDO_OUT_TAU_C 3
#define FLC_SLDO_OUT_TAU_N 4
#define FLC_SLDO_OUT_S 5
#define FLC_SLDO_OUT_Q 6
#define FLC_SLDO_OUT_XI1 7
#define FLC_SLDO_OUT_XI2 8
#define FLC_SLDO_OUT_DHAT_BN 9
#define FLC_SLDO_OUT_GUARD 10
#define FLC_SLDO_OUT_GUARD_TIME 11

typedef struct {
    flc_sldo_real x[39];
} flc_sldo_state;

typedef struct {
    flc_sldo_real l1;
    flc_sldo_real l2;
    flc_sldo_real wf;
    flc_sldo_real zeta;
    flc_sldo_real eta;
    flc_sldo_real alpha;
    flc_sldo_real sgn_delta;
    flc_sldo_real k1;
    flc_sldo_real k2;
} flc_sldo_params;

void flc_sldo_default_params(flc_sldo_params *p);
int flc_sldo_init(flc_sldo_state *s, const flc_sldo_params *p, const flc_sldo_real *x0);
int flc_sldo_output(const flc_sldo_state *s, const flc_sldo_params *p, const flc_sldo_real *meas, flc_sldo_real *out);
int flc_sldo_update(flc_sldo_state *s, const flc_sldo_params *p, const flc_sldo_real *meas, const flc_sldo_real *fed);
int flc_sldo_step(flc_sldo_state *s, const flc_sldo_params *p, const flc_sldo_real *meas, flc_sldo_real *u_out);
const char *flc_sldo_error_message(int code);

#endif
