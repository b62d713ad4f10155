/*
 * Track alignment from a CSV file: the C twin of bogie_core.track.SampledTrack
 * (not-a-knot cubic spline as scipy's CubicSpline; outside the data the end values
 * fade to zero by a raised cosine over run_in m, bogie_core.track.run_in) and
 * of the cubic Hermite rail input of bogie_core.units.WheelsetUnit.step.
 * Tested against the core in tests/native/test_formulas.py.
 */
#ifndef _WIN32
#define _POSIX_C_SOURCE 200809L /* open, fdopen, O_CLOEXEC under -std=c99 */
#endif
#include "track.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <fcntl.h>
#include <sys/stat.h>
#ifndef _WIN32
#include <unistd.h>
#endif

/* largest track file read (bytes): bogie_core.track.MAX_TRACK_BYTES */
#define BN_TRACK_MAX_BYTES (64L * 1024 * 1024)

void bn_track_free(bn_track *t)
{
    free(t->x);
    free(t->c);
    memset(t, 0, sizeof *t);
}

/* Slopes of the not-a-knot spline (scipy.interpolate.CubicSpline), tridiagonal system by elimination. */
static int spline(bn_track *t, const double *x, const double *y, int n)
{
    double *lo = calloc(n, sizeof(double)), *di = calloc(n, sizeof(double)), *up = calloc(n, sizeof(double));
    double *b = calloc(n, sizeof(double)), *dx = calloc(n, sizeof(double)), *sl = calloc(n, sizeof(double));
    int ok = lo && di && up && b && dx && sl;
    if (ok) {
        for (int i = 0; i < n - 1; i++) {
            dx[i] = x[i + 1] - x[i];
            sl[i] = (y[i + 1] - y[i]) / dx[i];
        }
        for (int i = 1; i < n - 1; i++) {
            di[i] = 2.0 * (dx[i - 1] + dx[i]);
            up[i] = dx[i - 1];
            lo[i] = dx[i];
            b[i] = 3.0 * (dx[i] * sl[i - 1] + dx[i - 1] * sl[i]);
        }
        double d = x[2] - x[0];
        di[0] = dx[1];
        up[0] = d;
        b[0] = ((dx[0] + 2.0 * d) * dx[1] * sl[0] + dx[0] * dx[0] * sl[1]) / d;
        d = x[n - 1] - x[n - 3];
        di[n - 1] = dx[n - 3];
        lo[n - 1] = d;
        b[n - 1] = (dx[n - 2] * dx[n - 2] * sl[n - 3] + (2.0 * d + dx[n - 2]) * dx[n - 3] * sl[n - 2]) / d;
        /* row i: lo[i] s[i-1] + di[i] s[i] + up[i] s[i+1] = b[i]; Thomas algorithm */
        for (int i = 1; i < n; i++) {
            double f = lo[i] / di[i - 1];
            di[i] -= f * up[i - 1];
            b[i] -= f * b[i - 1];
        }
        b[n - 1] /= di[n - 1];
        for (int i = n - 2; i >= 0; i--) b[i] = (b[i] - up[i] * b[i + 1]) / di[i];
        t->c = malloc(sizeof(double) * 4 * (n - 1));
        t->x = malloc(sizeof(double) * (n - 1));
        ok = t->c && t->x;
        for (int i = 0; ok && i < n - 1; i++) {
            double tt = (b[i] + b[i + 1] - 2.0 * sl[i]) / dx[i];
            t->c[4 * i] = tt / dx[i];
            t->c[4 * i + 1] = (sl[i] - b[i]) / dx[i] - tt;
            t->c[4 * i + 2] = b[i];
            t->c[4 * i + 3] = y[i];
            t->x[i] = x[i];
        }
    }
    free(lo); free(di); free(up); free(b); free(dx); free(sl);
    return ok ? 0 : -1;
}

/* A comment '# wavelength_min_m = <m>' (bogie_core.track._wavelength_line): 1 and *lam set, 0 for any other
   comment, -1 for a bad value. */
static int wavelength_line(const char *p, double *lam)
{
    static const char key[] = "wavelength_min_m";
    char *end;
    while (*p == '#') p++;
    while (isspace((unsigned char)*p)) p++;
    if (strncmp(p, key, sizeof key - 1)) return 0;
    p += sizeof key - 1;
    while (isspace((unsigned char)*p)) p++;
    if (*p != '=') return 0;
    *lam = strtod(p + 1, &end);
    while (isspace((unsigned char)*end)) end++;
    return (end != p + 1 && *end == '\0' && isfinite(*lam) && *lam > 0) ? 1 : -1;
}

/* The file opened for reading if it is a regular file of at most max_bytes, else NULL with msg set: a FIFO would
   block the opening and the read, /dev/zero never ends (never opened blocking). */
FILE *bn_open_regular(const char *path, const char *key, const char *what, long max_bytes, char *msg, size_t len)
{
    struct stat st;
#ifdef _WIN32
    if (stat(path, &st) == 0 && !S_ISREG(st.st_mode)) {
        snprintf(msg, len, "%s = '%s': not a regular file (expected a %s)", key, path, what);
        return NULL;
    }
    FILE *f = fopen(path, "r");
    if (f && fstat(fileno(f), &st) == 0 && st.st_size > max_bytes) {
        fclose(f);
        snprintf(msg, len, "%s = '%s': file larger than %ld bytes", key, path, max_bytes);
        return NULL;
    }
#else
    int fd = open(path, O_RDONLY | O_NONBLOCK | O_CLOEXEC);
    FILE *f = NULL;
    if (fd >= 0 && (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode))) {
        close(fd);
        snprintf(msg, len, "%s = '%s': not a regular file (expected a %s)", key, path, what);
        return NULL;
    }
    if (fd >= 0 && st.st_size > max_bytes) {
        close(fd);
        snprintf(msg, len, "%s = '%s': file larger than %ld bytes", key, path, max_bytes);
        return NULL;
    }
    if (fd >= 0 && fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK) == 0) f = fdopen(fd, "r");
    if (fd >= 0 && !f) close(fd);
#endif
    if (!f) snprintf(msg, len, "%s = '%s': expected a readable %s (%s)", key, path, what, strerror(errno));
    return f;
}

static FILE *open_track(const char *path, char *msg, size_t len)
{
    return bn_open_regular(path, "track_file", "track CSV", BN_TRACK_MAX_BYTES, msg, len);
}

int bn_track_load(bn_track *t, const char *path, double uniform_rtol, double run_in, char *msg, size_t len)
{
    FILE *f = open_track(path, msg, len);
    char line[4096];
    double *xs = NULL, *ys = NULL, lam = 0.0, lambda_min = 0.0;
    int n = 0, cap = 0, lineno = 0, rc = -1;
    bn_track_free(t);
    if (!f) return -1;
    while (fgets(line, sizeof line, f)) {
        char *p = line, *end;
        lineno++;
        while (isspace((unsigned char)*p)) p++;
        if (*p == '#') {
            int w = wavelength_line(p, &lam);
            if (w < 0) {
                snprintf(msg, len, "track_file = '%s': line %d: wavelength_min_m: expected a wavelength > 0 m", path,
                         lineno);
                goto done;
            }
            if (w) lambda_min = lam;
            continue;
        }
        if (*p == '\0') continue;
        double a = strtod(p, &end);
        int good = end != p;
        p = end;
        while (good && isspace((unsigned char)*p)) p++;
        good = good && *p == ',';
        double bval = good ? strtod(p + 1, &end) : 0.0;
        good = good && end != p + 1;
        if (!good) {
            if (n == 0) continue; /* header */
            snprintf(msg, len, "track_file = '%s': line %d: expected two numbers 'distance_m, alignment_m'", path,
                     lineno);
            goto done;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 1024;
            double *nx = realloc(xs, sizeof(double) * cap), *ny = realloc(ys, sizeof(double) * cap);
            if (nx) xs = nx;
            if (ny) ys = ny;
            if (!nx || !ny) {
                snprintf(msg, len, "track_file = '%s': out of memory", path);
                goto done;
            }
        }
        xs[n] = a;
        ys[n++] = bval;
    }
    if (n < 4) {
        snprintf(msg, len, "track_file = '%s': expected at least 4 rows of 'distance_m, alignment_m'", path);
        goto done;
    }
    for (int i = 0; i < n; i++)
        if (!isfinite(xs[i]) || !isfinite(ys[i])) {
            snprintf(msg, len, "track_file = '%s': track distances and alignments must be finite", path);
            goto done;
        }
    for (int i = 0; i + 1 < n; i++)
        if (!(xs[i + 1] > xs[i])) {
            snprintf(msg, len, "track_file = '%s': track distances must be strictly increasing", path);
            goto done;
        }
    if (spline(t, xs, ys, n)) {
        snprintf(msg, len, "track_file = '%s': out of memory", path);
        goto done;
    }
    t->n = n - 1;
    t->lo = xs[0];
    t->hi = xs[n - 1];
    double mean = (t->hi - t->lo) / (n - 1);
    int uniform = 1;
    for (int i = 0; i + 1 < n; i++)
        if (!(fabs((xs[i + 1] - xs[i]) - mean) <= uniform_rtol * mean)) uniform = 0;
    t->inv_ds = uniform ? 1.0 / mean : 0.0;
    t->ds_max = 0.0; /* bogie_core.track.SampledTrack.shortest_wavelength is twice the largest spacing */
    for (int i = 0; i + 1 < n; i++)
        if (xs[i + 1] - xs[i] > t->ds_max) t->ds_max = xs[i + 1] - xs[i];
    t->lambda_min = lambda_min;
    t->y_lo = ys[0];
    t->y_hi = ys[n - 1];
    t->run_in = run_in;
    rc = 0;
done:
    fclose(f);
    free(xs);
    free(ys);
    return rc;
}

/* bogie_core.track.run_in: the end value y_end faded to zero over L at a distance d beyond it; dir = ds/dd */
static void run_in(double y_end, double d, double L, double dir, double *out)
{
    if (!(d < L) || y_end == 0.0) return;
    const double pi = 3.141592653589793; /* Python's math.pi */
    double k = pi / L, c = cos(k * d), sn = sin(k * d);
    out[0] = 0.5 * y_end * (1.0 + c);
    out[1] = -0.5 * dir * y_end * k * sn;
    out[2] = -0.5 * y_end * k * k * c;
}

void bn_track_derivatives(const bn_track *t, double s, double *out)
{
    out[0] = out[1] = out[2] = 0.0;
    if (!t->n) return;
    if (s < t->lo) {
        run_in(t->y_lo, t->lo - s, t->run_in, -1.0, out);
        return;
    }
    if (s > t->hi) {
        run_in(t->y_hi, s - t->hi, t->run_in, 1.0, out);
        return;
    }
    if (!(t->lo <= s && s <= t->hi)) return; /* NaN */
    long i;
    if (t->inv_ds) {
        i = (long)((s - t->lo) * t->inv_ds);
    } else { /* bisect_right(x, s) - 1 */
        long a = 0, b = t->n;
        while (a < b) {
            long m = (a + b) / 2;
            if (s < t->x[m]) b = m; else a = m + 1;
        }
        i = a - 1;
    }
    if (i > t->n - 1) i = t->n - 1;
    double d = s - t->x[i];
    const double *c = t->c + 4 * i;
    out[0] = ((c[0] * d + c[1]) * d + c[2]) * d + c[3];
    out[1] = (3.0 * c[0] * d + 2.0 * c[1]) * d + c[2];
    out[2] = 6.0 * c[0] * d + 2.0 * c[1];
}

void bn_track_hermite(const double *now, const double *next, double v, double h, double *coef)
{
    double y0 = now[0], y1 = next[0], yd0 = v * now[1], yd1 = v * next[1];
    coef[0] = y0;
    coef[1] = yd0;
    coef[2] = 2 * (3 * (y1 - y0) / h - 2 * yd0 - yd1) / h;
    coef[3] = 6 * (2 * (y0 - y1) / h + yd0 + yd1) / (h * h);
}

double bn_track_shortest_wavelength(const bn_track *t)
{
    if (!t->n) return HUGE_VAL;
    return t->lambda_min > 0 ? t->lambda_min : 2.0 * t->ds_max;
}
