/* Exact stepper of one unit (stepper.c): bogie_core.partition.BlockStepper in C. */
#ifndef BN_STEPPER_H
#define BN_STEPPER_H

#include "bogie_native.h"

#define BN_MAX_NZ 8                            /* 2n: state size */
#define BN_MAX_IN 64                           /* n_in */
#define BN_MAX_EXT 64                          /* n_ext */
#define BN_MAX_OUT 32                          /* outputs */
#define BN_MAX_COLS (BN_MAX_NZ + BN_MAX_IN)    /* [z; x_in] */
#define BN_MAX_VEC (BN_MAX_NZ + BN_MAX_EXT)    /* [z; ext] */
#define BN_MAX_AUG (3 * BN_MAX_NZ)             /* Van Loan's augmented matrix: 2n + 4n */
#define BN_MAX_TRK 3                           /* tracked outputs (in-step extrema) */
#define BN_MAX_ROWS (BN_MAX_NZ + BN_MAX_OUT + 9 + 4 * BN_MAX_TRK)
#define BN_MAX_PIECES 64                       /* pieces of one region in a step (events + 1) */
#define BN_CACHE 8

/* BN_STEP_OUTSIDE: the profile law's wheelset left its contact table (profile.c) */
enum { BN_STEP_OK = 0, BN_STEP_FAILED = 1, BN_STEP_TOO_MANY_EVENTS = 2, BN_STEP_OUTSIDE = 3 };

#define BN_MAX_ROWS4 ((BN_MAX_ROWS + 3) / 4 * 4) /* rows padded to a multiple of four */

typedef struct {
    /* the step matrix over [z; ext] in panels of four rows: row i, column j at ((i / 4) cols + j) 4 + i % 4
       (product); the padding rows are zero */
    double T[BN_MAX_ROWS4 * BN_MAX_VEC];
    double v, h;
    unsigned long used;
    int region, valid;
} bn_entry;

typedef struct {
    const bn_unit_def *def;
    const bn_layout *lay;
    int variant;
    const double *p;
    double law[3];
    double v_last;
    int has_v_last;
    unsigned long tick;
    int last; /* the cache entry step_matrix returned last */
    bn_entry cache[BN_CACHE];
    /* workspace */
    double A[BN_MAX_NZ * BN_MAX_NZ], L[2 * BN_MAX_NZ * BN_MAX_IN];
    double OB[BN_MAX_OUT * BN_MAX_COLS], SW[3 * BN_MAX_COLS];
    double F[BN_MAX_COLS * BN_MAX_COLS], Fh[BN_MAX_COLS * BN_MAX_COLS], R[BN_MAX_ROWS * BN_MAX_COLS];
    double work1[BN_MAX_IN * BN_MAX_IN], work2[BN_MAX_IN * BN_MAX_IN];
    double TR[2 * BN_MAX_TRK * BN_MAX_COLS];
    /* the last step's pieces of one contact region: length, tracked values and rates at both ends */
    int n_pieces;
    double piece_tau[BN_MAX_PIECES], piece_a[BN_MAX_PIECES][2 * BN_MAX_TRK], piece_b[BN_MAX_PIECES][2 * BN_MAX_TRK];
} bn_stepper;

/* C = A B, row-major: A n x k, B k x m */
void bn_matmul(int n, int k, int m, const double *A, const double *B, double *C);
void bn_stepper_clear(bn_stepper *s);
void bn_stepper_law(bn_stepper *s);
void bn_x_in(const bn_stepper *s, const double *vec, double *x);
/* the generated matrices A, L, OB, SW and law of contact region ``region`` (-1, 0, 1) at speed v into s */
void bn_region_matrices(bn_stepper *s, int region, double v);
/* Phi (2n x 2n) and Gam (2n x 4n: Gamma_0..Gamma_3) of a step of tau from the matrices in s (Van Loan) */
int bn_phi_gamma(bn_stepper *s, double tau, double *Phi, double *Gam);
int bn_region_now(const bn_stepper *s, const double *vec);
void bn_outputs_now(bn_stepper *s, const double *vec, int region, double v, double *out);
/* (min, max) of the tracked outputs over the last step's pieces (BlockStepper._extrema) */
void bn_extrema(const bn_stepper *s, double *lo, double *hi);
int bn_step(bn_stepper *s, double *vec, int *region, double v, double h, double *out, int *events);

#endif
