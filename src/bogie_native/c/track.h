/* Track alignment from a CSV file (track.c): bogie_core.track.SampledTrack in C. */
#ifndef BN_TRACK_H
#define BN_TRACK_H

#include <stddef.h>

typedef struct {
    long n;          /* number of spline pieces (0: ideal track) */
    double *x, *c;   /* piece starts; coefficients (a, b, c, e) per piece */
    double lo, hi, inv_ds;
    double ds_max;   /* largest sample spacing (m) */
    double lambda_min; /* the file's '# wavelength_min_m = <m>' line (m), 0 without one */
    double y_lo, y_hi; /* alignment at the first and the last sample (m) */
    double run_in;     /* length (m) over which they fade to zero outside the data */
} bn_track;

#include <stdio.h>

/* ``path`` opened for reading if it is a regular file of at most max_bytes (a symbolic link is followed to what
   it names), else NULL with a one-line msg "key = 'path': ..." naming what the file should be (``what``: "track CSV") */
FILE *bn_open_regular(const char *path, const char *key, const char *what, long max_bytes, char *msg, size_t len);
int bn_track_load(bn_track *t, const char *path, double uniform_rtol, double run_in, char *msg, size_t len);
void bn_track_free(bn_track *t);
/* shortest wavelength (m) of the alignment: the file's wavelength_min_m, else twice the largest spacing;
   inf for the ideal track */
double bn_track_shortest_wavelength(const bn_track *t);
/* (y_t, dy_t/ds, d2y_t/ds2) at s; outside the data the end values fade to zero over run_in m */
void bn_track_derivatives(const bn_track *t, double s, double *out);
/* rail input Taylor coefficients over a step h at speed v from the track at both ends */
void bn_track_hermite(const double *now, const double *next, double v, double h, double *coef);

#endif
