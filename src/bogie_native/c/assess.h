/* In-step extrema, sub-step count, 20 Hz low-pass and 2 m window mean (assess.c); fmus/README.md "In-step extrema". */
#ifndef BN_ASSESS_H
#define BN_ASSESS_H

#define BN_LP_N 5                  /* low-pass state [w, w', w'', w''', I] */
#define BN_LP_AUG (BN_LP_N + 4)    /* Van Loan's augmented matrix with a cubic input */
#define BN_LP_CACHE 4
#define BN_WINDOW_CAP 8192         /* intervals held by the 2 m window */

typedef struct {
    double tau[BN_LP_CACHE], phi[BN_LP_CACHE][BN_LP_N * BN_LP_AUG];
    unsigned long used[BN_LP_CACHE], tick;
    int valid[BN_LP_CACHE];
} bn_lp_maps;

typedef struct {
    int head, count;
    double d, J, distance;
    double item_d[BN_WINDOW_CAP], item_J[BN_WINDOW_CAP];
} bn_window;

/* bogie_core.partition.hermite_extrema: (min, max) over [0, tau] of the cubic Hermite */
void bn_hermite_extrema(double p0, double m0, double p1, double m1, double tau, double *lo, double *hi);
/* bogie_core.units.WheelsetUnit.substeps */
int bn_substeps(double lambda_min, double per_wavelength, double step_max, double v, double h);
/* bogie_core.assessment.ExactLowPass.advance; aug the exported augmented matrix (BN_LP_AUG^2) */
int bn_lowpass_advance(bn_lp_maps *maps, const double *aug, double *x, double tau, double x0, double d0, double x1,
                       double d1);
/* bogie_core.assessment.DistanceWindowMean: push returns -1 when the window would hold too many intervals */
int bn_window_push(bn_window *w, double window, double d, double J);
double bn_window_mean(const bn_window *w, double window, double fallback);
int bn_window_full(const bn_window *w, double window);

#endif
