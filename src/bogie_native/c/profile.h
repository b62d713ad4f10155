/* The profile contact law of a law table and its exponential sub-steps (profile.c): the C twins of
   bogie_core.wheelrail.wheelset.ProfileContactLaw, polach.translational_forces and
   bogie_core.partition.BlockStepper.step_exponential. */
#ifndef BN_PROFILE_H
#define BN_PROFILE_H

#include <stddef.h>

#include "stepper.h"

/* the columns of a table row (ProfileContactLaw.columns): delta_r, tan gamma_l, tan gamma_r, f_xi_l, f_xi_r,
   f_eta_l, f_eta_r, N_l, N_r */
#define BN_LAW_COLS 9

typedef struct {
    long n;         /* rows (0: no table loaded) */
    double *y, *c;  /* y (m), strictly increasing; c: BN_LAW_COLS columns per row */
    int uniform;    /* equal spacing within 1e-9 (row by division, not by search) */
    double axle_load, l_0, r_0, mu;
    int polach;     /* creep: 1 Polach, 0 linear */
} bn_law;

/* Read a law table (the contact_geometry.csv format with ProfileContactLaw.to_csv's optional columns): 0, or
   -1 with a one-line msg naming the parameter ``key``. Missing f and N columns take f_xi, f_eta (N) and
   Q / cos gamma (Q = axle_load / 2). */
int bn_law_load(bn_law *law, const char *path, const char *key, double axle_load, double f_xi, double f_eta,
                char *msg, size_t len);
void bn_law_free(bn_law *law);
/* ProfileContactLaw.row: the columns at y; -1 outside the table */
int bn_law_row(const bn_law *law, double y, double *row);
/* polach.translational_forces */
void bn_polach(double f_xi, double f_eta, double mu_n, double nu_x, double nu_y, double *fx, double *fy);
/* ProfileContactLaw.components: (F_creep, M_creep, F_normal, M_normal); -1 outside the table */
int bn_law_components(const bn_law *law, double y, double yd, double psi, double psid, double v, double *out);

/* ProfileContactLaw.centred: the law's Jacobian at the centre as a linear contact law (docs/model.md section 3),
   central differences over dy (m, wheelset.CENTRED_DY); -1 if the table does not reach +-dy */
typedef struct {
    double f_xi, f_eta, lambda_e, k_gy, k_gpsi;
} bn_centred;
int bn_law_centred(const bn_law *law, double dy, bn_centred *out);

/* The outputs the profile law sets (WheelsetUnit._saturate_outputs): der(y,2), der(psi,2), H, F_creep, M_creep,
   F_gravity, M_gravity */
enum { BN_NL_YDD, BN_NL_PSIDD, BN_NL_H, BN_NL_FC, BN_NL_MC, BN_NL_FG, BN_NL_MG, BN_NL_N };

/* WheelsetUnit._saturate_outputs: at state z and inputs x, the residual of the law (at speed v) beyond its centred
   Jacobian (at v_lin, the speed of the linear outputs) added to the accelerations (masses m_w, I_w: kg, kg m^2),
   the law's forces in place of the linear ones; -1 outside the table */
int bn_law_saturate(const bn_law *law, const bn_centred *cl, const bn_stepper *s, const int *out_nl, double m_w,
                    double I_w, const double *z, const double *x, double v, double v_lin, double *out);

#define BN_EXP_CACHE 8
/* The maps of exponential steps of tau at one speed (partition.ExponentialMaps): Phi (2n x 2n), GL (2n x n_in),
   G0, G1 (2n x n), S (n_in x n_in); and the output matrix OB of the free region at that speed. */
typedef struct {
    int valid;
    double v, tau;
    unsigned long used;
    double Phi[BN_MAX_NZ * BN_MAX_NZ], GL[BN_MAX_NZ * BN_MAX_IN], G0[BN_MAX_NZ * BN_MAX_NZ / 2],
        G1[BN_MAX_NZ * BN_MAX_NZ / 2], S[BN_MAX_IN * BN_MAX_IN];
} bn_exp_maps;

typedef struct {
    bn_exp_maps maps[BN_EXP_CACHE];
    unsigned long tick;
    int ob_valid;
    double ob_v, OB[BN_MAX_OUT * BN_MAX_COLS];
} bn_exp_cache;

/* BlockStepper.step_exponential with WheelsetUnit._creep_correction as the residual (WheelsetUnit._advance of the
   profile law): ETD2RK over h (s) on the exact linear part (the free region's matrices in s at speed v_lin, at the
   centred law's parameters; the law's residual at v and the centred law's at v_lin), a step whose embedded error max |delta_i| / tol_i exceeds 1 done as two halves, at most
   max_halvings deep. z updated in vec, the linear outputs at the end in out, x_in at the end in x_end, the
   halvings added to *halvings. BN_STEP_OK, BN_STEP_FAILED (non-finite) or BN_STEP_OUTSIDE (beyond the table). */
int bn_law_exp_step(bn_stepper *s, bn_exp_cache *cache, const bn_law *law, const bn_centred *cl, const double *minv,
                    double *vec, double v, double v_lin, double h, const double *tol, int max_halvings, double *out,
                    double *x_end, long *halvings);

#endif
