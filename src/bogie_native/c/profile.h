/* The profile contact law of a law table and its Runge-Kutta sub-steps (profile.c): the C twins of
   bogie_core.wheelrail.wheelset.ProfileContactLaw, polach.translational_forces and
   bogie_core.partition.BlockStepper.step_nonlinear. */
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

/* The outputs of the nonlinear path that the law adds to (WheelsetUnit._saturate_outputs): der(y,2),
   der(psi,2), H, F_creep, M_creep, F_gravity, M_gravity */
enum { BN_NL_YDD, BN_NL_PSIDD, BN_NL_H, BN_NL_FC, BN_NL_MC, BN_NL_FG, BN_NL_MG, BN_NL_N };

/* WheelsetUnit._saturate_outputs: the law's forces at state z and inputs x added to the linear outputs; masses
   m_w, I_w (kg, kg m^2); -1 outside the table */
int bn_law_saturate(const bn_law *law, const bn_stepper *s, const int *out_nl, double m_w, double I_w,
                    const double *z, const double *x, double v, double *out);
/* The free region's matrices at one speed as the Runge-Kutta steps use them: the acceleration rows of A, the
   forcing L0 and the output matrix OB (valid = 0 after the parameters changed), and the columns of L0 that are
   not zero in any row (the inputs the right-hand side reads besides the rail's). */
typedef struct {
    int valid, n_cols;
    double v;
    double A[BN_MAX_NZ * BN_MAX_NZ / 2], L0[BN_MAX_NZ / 2 * BN_MAX_IN], OB[BN_MAX_OUT * BN_MAX_COLS];
    int cols[BN_MAX_IN];
} bn_law_mats;

/* BlockStepper.step_nonlinear with the law's force as the extra force (WheelsetUnit._advance): substeps
   classical Runge-Kutta steps over h (s) of z' = A z + [0; L0 x(tau) + minv F(z, x(tau))] from vec = [z; ext]
   in the free region (its matrices from mats, filled at a new v); z updated in vec, the linear outputs at the end in out and the inputs x_in at the end in
   x_end. BN_STEP_OK, BN_STEP_FAILED (non-finite) or BN_STEP_OUTSIDE (beyond the table). */
int bn_law_step(bn_stepper *s, bn_law_mats *mats, const bn_law *law, const double *minv, double *vec, double v,
                double h, int substeps, double *out, double *x_end);

#endif
