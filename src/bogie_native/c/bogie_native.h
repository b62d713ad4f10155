/*
 * bogie_native: the C runtime of the native bogie FMUs (see docs/native.md).
 *
 * A unit is described by one generated file (bogie_native.export): its
 * variables, and per traced variant and contact region the matrices of the
 * core's assembly as straight-line code of the parameters p[] and the speed v.
 * runtime.c turns them into exact step matrices (matrix exponential of Van
 * Loan's augmented matrix) and steps them as bogie_core.partition does.
 */
#ifndef BOGIE_NATIVE_H
#define BOGIE_NATIVE_H

#include <stddef.h>

typedef struct {
    unsigned vr;
    char type;  /* 'R' Real, 'I' Integer, 'S' String */
    char kind;  /* 'p' parameter, 'i' input, 'o' output */
    int index;  /* in p[] / s[], ports[] or out[] */
    const char *name;
} bn_var;

typedef struct {
    int n, n_e, n_F, n_in, n_ext, nc, iy, ir, n_regions;
    int profile;       /* 1: the profile contact law's variant (the nonlinear path, profile.c) */
    const double *P;   /* n_in x n_ext: x_in = P ext */
    const double *D;   /* n_in x n_in: shift generator of the input polynomials */
    const double *REL; /* 2 nc x (2n + n_ext): (y_r, dy_r) of the contact from vec */
} bn_layout;

/* the parameters the profile law's runtime reads (p_profile: export.PROFILE_P in this order) */
enum { BN_PP_MU, BN_PP_P0, BN_PP_FXI, BN_PP_FETA, BN_PP_L0, BN_PP_R0, BN_PP_MW, BN_PP_IW, BN_PP_DELTA, BN_PP_N };

typedef struct bn_unit_def {
    const char *name, *guid;
    int n_vars;
    const bn_var *vars;
    int n_p;
    const double *p_start;
    int n_s;
    const char *const *s_start;
    int n_ports;
    const double *in_start;
    int n_out;
    int v_port, track, s_track_file, p_x;
    int out_y, out_psi, out_y_track;
    int n_variants;
    const bn_layout *layouts;
    int (*select)(const double *p, const char *const *s, char *msg, size_t len);
    /* A (2n x 2n), L (4n x n_in), OB (n_out x (2n+n_in)), SW (3nc x (2n+n_in)), law (k_r, c_r, delta) */
    void (*matrices)(int variant, int region, const double *p, double v, double *A, double *L, double *OB,
                     double *SW, double *law);
    void (*initial)(int variant, const double *p, double *z);
    /* the profile variant's inverse masses (n) of the nonlinear path's extra force */
    void (*inverse_mass)(int variant, const double *p, double *w);
    double v_min, y_max, psi_max, flange_height;
    double speed_grid, graze_margin, event_rtol;
    int max_events, max_refine;
    double default_step, uniform_rtol, run_in;
    /* in-step extrema: the output matrix has n_lin rows; trk[] are the tracked ones (their x_max, x_min at
       out_trk[2k], out_trk[2k+1]); WheelRail: H_lp, H_2m and its extremes, sub-steps (-1 / 0 where absent) */
    int n_lin, n_trk;
    const int *trk, *out_trk;
    int out_hlp, out_h2m, out_h2m_max, out_h2m_min;
    int substeps, p_spw, p_step_max;
    const double *port_D;  /* n_ports x n_ports: Taylor-shift generator of the ports (exported) */
    const double *lp_aug;  /* the 20 Hz low-pass's augmented matrix (bogie_core.assessment.ExactLowPass) */
    double window;         /* H_2m window (m) */
    const unsigned char *reaches; /* n_ports x n_out: 1 where an input reaches an output directly (structure) */
    /* the profile law's runtime (NULL / -1 where absent): p[] indices of export.PROFILE_P (BN_PP_*), out[]
       indices of export.PROFILE_OUT (profile.h BN_NL_*), the String parameters contact_table and profile_creep */
    const int *p_profile, *out_nl;
    int s_contact_table, s_profile_creep;
    /* p[] indices of the contact law's parameters of the conicity model that the centred law replaces in the
       profile model's linear part: f_xi, f_eta, lambda_e, k_gy, k_gpsi, k_r, delta, c_r (export.LINEAR_LAW) */
    const int *p_linear_law;
    double centred_dy;     /* wheelset.CENTRED_DY (m) */
    const double *exp_tol; /* WheelsetUnit.EXPONENTIAL_TOL on (y, psi, y', psi') */
    int exp_halvings;      /* WheelsetUnit.EXPONENTIAL_HALVINGS */
    double exp_speed_grid; /* WheelsetUnit.EXPONENTIAL_SPEED_GRID (relative) */
} bn_unit_def;

extern const bn_unit_def BN_UNIT;

/* Exposed for the tests (tests/native) that compare the formulas living in C with the core. */
double bn_hermite_max(double p0, double m0, double p1, double m1, double tau);
int bn_classify(double y_r, double yd_r, double k_r, double c_r, double delta);
int bn_expm(int n, const double *A, double *out);

#endif
