/*
 * The profile contact law of a law table and the Runge-Kutta sub-steps of the nonlinear path: the C twins of
 * bogie_core.wheelrail.wheelset.ProfileContactLaw (from_csv, row, components), of
 * bogie_core.wheelrail.polach.translational_forces, of bogie_core.units.WheelsetUnit._saturate_outputs and of
 * bogie_core.partition.BlockStepper.step_nonlinear. C cannot compute wheel/rail geometry: the table is the
 * unit's input (ProfileContactLaw.to_csv writes it). Tested against the core in tests/native/test_profile.py.
 */
#include "profile.h"

#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "track.h"

/* largest contact table read (bytes) */
#define BN_LAW_MAX_BYTES (16L * 1024 * 1024)
#define BN_LAW_LINE 8192
#define BN_LAW_MAX_FIELDS 64

/* the columns a table must have, then the optional ones (wheelset.TABLE_COLUMNS, LAW_COLUMNS) */
static const char *const NEED[] = {"y_m", "delta_r_m", "gamma_left_rad", "gamma_right_rad"};
static const char *const OPTIONAL[] = {"tan_gamma_left", "tan_gamma_right", "f_xi_left_N", "f_xi_right_N",
                                       "f_eta_left_N", "f_eta_right_N", "N_left_N", "N_right_N"};
enum { N_NEED = 4, N_OPTIONAL = 8, N_READ = N_NEED + N_OPTIONAL };

void bn_law_free(bn_law *law)
{
    free(law->y);
    free(law->c);
    law->y = law->c = NULL;
    law->n = 0;
}

/* Split ``line`` at commas in place into at most BN_LAW_MAX_FIELDS fields; their number. */
static int split(char *line, char **field)
{
    int n = 0;
    char *p = line;
    for (;;) {
        if (n == BN_LAW_MAX_FIELDS) return n + 1;
        field[n++] = p;
        char *comma = strchr(p, ',');
        if (!comma) break;
        *comma = '\0';
        p = comma + 1;
    }
    return n;
}

/* A whole field as a number (Python's float(): surrounding blanks allowed); 0 if it is not one. */
static int number(const char *text, double *x)
{
    char *end;
    while (isspace((unsigned char)*text)) text++;
    if (!*text) return 0;
    *x = strtod(text, &end);
    while (isspace((unsigned char)*end)) end++;
    return end != text && *end == '\0';
}

static void strip(char *text, char **out)
{
    while (isspace((unsigned char)*text)) text++;
    size_t n = strlen(text);
    while (n && isspace((unsigned char)text[n - 1])) text[--n] = '\0';
    *out = text;
}

int bn_law_load(bn_law *law, const char *path, const char *key, double axle_load, double f_xi, double f_eta,
                char *msg, size_t len)
{
    char line[BN_LAW_LINE], *field[BN_LAW_MAX_FIELDS + 1];
    int at[N_READ], lineno = 1, rc = -1;
    long n = 0, cap = 0;
    double *rows = NULL; /* N_READ per row, NAN where a column is absent */
    bn_law_free(law);
    FILE *f = bn_open_regular(path, key, "contact table CSV", BN_LAW_MAX_BYTES, msg, len);
    if (!f) return -1;
    if (!fgets(line, sizeof line, f)) {
        snprintf(msg, len, "%s = '%s': empty contact table", key, path);
        goto done;
    }
    line[strcspn(line, "\r\n")] = '\0';
    int nh = split(line, field);
    for (int j = 0; j < N_READ; j++) {
        at[j] = -1;
        for (int k = 0; k < nh && k < BN_LAW_MAX_FIELDS; k++) {
            char *name;
            strip(field[k], &name);
            if (strcmp(name, j < N_NEED ? NEED[j] : OPTIONAL[j - N_NEED]) == 0) at[j] = k;
        }
        if (j < N_NEED && at[j] < 0) {
            snprintf(msg, len, "%s = '%s': missing column %s (the format of contact_geometry.csv, bogie-cosim "
                     "contact)", key, path, NEED[j]);
            goto done;
        }
    }
    while (fgets(line, sizeof line, f)) {
        lineno++;
        size_t l = strlen(line);
        if (l == sizeof line - 1 && line[l - 1] != '\n') {
            snprintf(msg, len, "%s = '%s': line %d longer than %d bytes", key, path, lineno, BN_LAW_LINE - 2);
            goto done;
        }
        line[strcspn(line, "\r\n")] = '\0';
        char *p = line;
        while (isspace((unsigned char)*p)) p++;
        if (!*p) continue;
        int nf = split(line, field);
        if (n == cap) {
            cap = cap ? 2 * cap : 512;
            double *grown = realloc(rows, sizeof(double) * N_READ * cap);
            if (!grown) {
                snprintf(msg, len, "%s = '%s': out of memory", key, path);
                goto done;
            }
            rows = grown;
        }
        for (int j = 0; j < N_READ; j++) {
            double x = NAN;
            if (at[j] >= 0 && !(at[j] < nf && number(field[at[j]], &x))) {
                snprintf(msg, len, "%s = '%s': line %d is not a row of %d numbers", key, path, lineno, nh);
                goto done;
            }
            rows[n * N_READ + j] = x;
        }
        n++;
    }
    law->y = malloc(sizeof(double) * (n ? n : 1));
    law->c = malloc(sizeof(double) * BN_LAW_COLS * (n ? n : 1));
    if (!law->y || !law->c) {
        snprintf(msg, len, "%s = '%s': out of memory", key, path);
        goto done;
    }
    /* ProfileContactLaw.from_csv: the optional columns where present, else tan gamma, f_xi, f_eta, Q / cos gamma */
    double Q = 0.5 * axle_load;
    for (long k = 0; k < n; k++) {
        const double *r = rows + k * N_READ;
        double *c = law->c + k * BN_LAW_COLS;
        double given[N_OPTIONAL] = {tan(r[2]), tan(r[3]), f_xi, f_xi, f_eta, f_eta, Q / cos(r[2]), Q / cos(r[3])};
        law->y[k] = r[0];
        c[0] = r[1];
        for (int j = 0; j < N_OPTIONAL; j++) c[1 + j] = at[N_NEED + j] >= 0 ? r[N_NEED + j] : given[j];
    }
    law->n = n;
    /* ProfileContactLaw.__post_init__ */
    int increasing = n >= 3, finite = 1;
    for (long k = 0; k + 1 < n; k++)
        if (!(law->y[k + 1] - law->y[k] > 0.0)) increasing = 0;
    if (!increasing || !(law->y[0] < 0.0 && 0.0 < law->y[n - 1])) {
        snprintf(msg, len, "%s = '%s': y must increase strictly over at least 3 rows and enclose y = 0", key, path);
        goto done;
    }
    for (long k = 0; k < n * BN_LAW_COLS; k++) finite &= isfinite(law->c[k]) != 0;
    if (!finite) {
        snprintf(msg, len, "%s = '%s': the table holds a value that is not a finite number", key, path);
        goto done;
    }
    double dy0 = law->y[1] - law->y[0];
    law->uniform = 1; /* np.allclose(dy, dy[0], rtol=1e-9, atol=0) */
    for (long k = 0; k + 1 < n; k++)
        if (!(fabs((law->y[k + 1] - law->y[k]) - dy0) <= 1e-9 * fabs(dy0))) law->uniform = 0;
    rc = 0;
done:
    fclose(f);
    free(rows);
    if (rc) bn_law_free(law);
    return rc;
}

int bn_law_row(const bn_law *law, double y, double *row)
{
    const double *ys = law->y;
    long n = law->n, k;
    double w;
    if (!(ys[0] <= y && y <= ys[n - 1])) return -1;
    if (law->uniform) {
        double u = (y - ys[0]) / (ys[1] - ys[0]);
        k = (long)u;
        if (k > n - 2) k = n - 2;
        w = u - (double)k;
    } else { /* searchsorted(ys, y, side="right") - 1 */
        long a = 0, b = n;
        while (a < b) {
            long m = (a + b) / 2;
            if (y < ys[m]) b = m;
            else a = m + 1;
        }
        k = a - 1;
        if (k > n - 2) k = n - 2;
        w = (y - ys[k]) / (ys[k + 1] - ys[k]);
    }
    const double *c0 = law->c + k * BN_LAW_COLS, *c1 = c0 + BN_LAW_COLS;
    for (int j = 0; j < BN_LAW_COLS; j++) row[j] = c0[j] * (1.0 - w) + c1[j] * w;
    return 0;
}

void bn_polach(double f_xi, double f_eta, double mu_n, double nu_x, double nu_y, double *fx, double *fy)
{
    const double pi = 3.141592653589793; /* Python's math.pi */
    double s = hypot(nu_x, nu_y);
    if (s == 0.0) {
        *fx = *fy = 0.0;
        return;
    }
    double eps = pi * hypot(f_xi * nu_x, f_eta * nu_y) / (4.0 * mu_n);
    double f = 2.0 * mu_n / pi * (eps / (1.0 + eps * eps) + atan(eps));
    *fx = -f * nu_x / s;
    *fy = -f * nu_y / s;
}

int bn_law_components(const bn_law *law, double y, double yd, double psi, double psid, double v, double *out)
{
    double c[BN_LAW_COLS], fxl, fyl, fxr, fyr;
    if (bn_law_row(law, y, c)) return -1;
    /* ProfileContactLaw.wheel_forces */
    double nu_xl = -c[0] / (2.0 * law->r_0) - law->l_0 * psid / v;
    double nu_y = yd / v - psi;
    if (!law->polach) {
        fxl = -c[3] * nu_xl;
        fyl = -c[5] * nu_y;
        fxr = c[4] * nu_xl;
        fyr = -c[6] * nu_y;
    } else {
        bn_polach(c[3], c[5], law->mu * c[7], nu_xl, nu_y, &fxl, &fyl);
        bn_polach(c[4], c[6], law->mu * c[8], -nu_xl, nu_y, &fxr, &fyr);
    }
    double Q = 0.5 * law->axle_load;
    out[0] = fyl + fyr;
    out[1] = law->l_0 * (fxr - fxl);
    out[2] = Q * (c[2] - c[1]);
    out[3] = Q * law->l_0 * (c[1] + c[2]) * psi;
    return 0;
}

/* (y_r, y_r', psi, psi') at state z and inputs x (WheelsetUnit._relative: the rail at index 0 of u) */
static void relative(const bn_stepper *s, const double *z, const double *x, double *r)
{
    int n_e = s->lay->n_e;
    r[0] = z[0] - x[0];
    r[1] = z[2] - x[n_e];
    r[2] = z[1];
    r[3] = z[3];
}

int bn_law_saturate(const bn_law *law, const bn_stepper *s, const int *out_nl, double m_w, double I_w,
                    const double *z, const double *x, double v, double *out)
{
    double r[4], k[4];
    relative(s, z, x, r);
    if (bn_law_components(law, r[0], r[1], r[2], r[3], v, k)) return -1;
    out[out_nl[BN_NL_YDD]] += (k[0] + k[2]) / m_w;
    out[out_nl[BN_NL_PSIDD]] += (k[1] + k[3]) / I_w;
    out[out_nl[BN_NL_H]] -= k[0] + k[2];
    out[out_nl[BN_NL_FC]] += k[0];
    out[out_nl[BN_NL_MC]] += k[1];
    out[out_nl[BN_NL_FG]] += k[2];
    out[out_nl[BN_NL_MG]] += k[3];
    return 0;
}

typedef struct {
    const bn_stepper *s;
    const bn_law_mats *m;
    const bn_law *law;
    const double *minv;
    double x0[BN_MAX_IN], d1[BN_MAX_IN], d2[BN_MAX_IN], d3[BN_MAX_IN], v;
    int outside;
} rhs_t;

/* step_nonlinear's inputs(tau) = x0 + tau (d1 + tau (d2/2 + tau/6 d3)), entry i */
static double input(const rhs_t *q, double tau, int i)
{
    return q->x0[i] + tau * (q->d1[i] + tau * (0.5 * q->d2[i] + (tau / 6.0) * q->d3[i]));
}

/* step_nonlinear's rhs(tau, z): [q'; A_lower z + L0 x(tau) + minv F] (the free region: no flange term). Only the
   inputs with a column in L0 and the rail's are evaluated: a zero column adds nothing to the sums. */
static void rhs(rhs_t *q, double tau, const double *z, double *dz)
{
    const bn_stepper *s = q->s;
    const bn_law_mats *m = q->m;
    int n = s->lay->n, nz = 2 * n, n_in = s->lay->n_in, n_e = s->lay->n_e;
    double x[BN_MAX_IN], r[4], k[4], extra[2] = {0.0, 0.0};
    for (int c = 0; c < m->n_cols; c++) x[m->cols[c]] = input(q, tau, m->cols[c]);
    x[0] = input(q, tau, 0);
    x[n_e] = input(q, tau, n_e);
    relative(s, z, x, r);
    if (bn_law_components(q->law, r[0], r[1], r[2], r[3], q->v, k)) q->outside = 1;
    else {
        extra[0] = k[0] + k[2];
        extra[1] = k[1] + k[3];
    }
    for (int i = 0; i < n; i++) dz[i] = z[n + i];
    for (int i = 0; i < n; i++) {
        double acc = 0.0;
        for (int j = 0; j < nz; j++) acc += m->A[i * nz + j] * z[j];
        for (int c = 0; c < m->n_cols; c++) acc += m->L0[i * n_in + m->cols[c]] * x[m->cols[c]];
        dz[n + i] = acc + q->minv[i] * (i < 2 ? extra[i] : 0.0);
    }
}

/* The free region's matrices at v into mats (once per speed and parameters). */
static void fill(bn_stepper *s, bn_law_mats *m, double v)
{
    const bn_layout *L = s->lay;
    int n = L->n, nz = 2 * n, n_in = L->n_in;
    if (m->valid && m->v == v) return;
    bn_region_matrices(s, 0, v);
    memcpy(m->A, s->A + n * nz, sizeof(double) * n * nz);
    memcpy(m->L0, s->L, sizeof(double) * n * n_in);
    memcpy(m->OB, s->OB, sizeof(double) * s->def->n_lin * (nz + n_in));
    m->n_cols = 0;
    for (int j = 0; j < n_in; j++) {
        int used = 0;
        for (int i = 0; i < n; i++) used |= m->L0[i * n_in + j] != 0.0;
        if (used) m->cols[m->n_cols++] = j;
    }
    m->v = v;
    m->valid = 1;
}

static void matvec(int rows, int cols, const double *M, const double *x, double *y)
{
    for (int i = 0; i < rows; i++) {
        double acc = 0.0;
        for (int j = 0; j < cols; j++) acc += M[i * cols + j] * x[j];
        y[i] = acc;
    }
}

int bn_law_step(bn_stepper *s, bn_law_mats *mats, const bn_law *law, const double *minv, double *vec, double v,
                double h, int substeps, double *out, double *x_end)
{
    const bn_layout *L = s->lay;
    int n = L->n, nz = 2 * n, n_in = L->n_in;
    rhs_t q = {.s = s, .m = mats, .law = law, .minv = minv, .v = v, .outside = 0};
    double z[BN_MAX_NZ], t1[BN_MAX_NZ], k1[BN_MAX_NZ], k2[BN_MAX_NZ], k3[BN_MAX_NZ], k4[BN_MAX_NZ];
    double zx[BN_MAX_COLS];
    fill(s, mats, v);
    bn_x_in(s, vec, q.x0);
    matvec(n_in, n_in, L->D, q.x0, q.d1);
    matvec(n_in, n_in, L->D, q.d1, q.d2);
    matvec(n_in, n_in, L->D, q.d2, q.d3);
    memcpy(z, vec, sizeof(double) * nz);
    double dt = h / substeps;
    for (int k = 0; k < substeps; k++) {
        double t = k * dt;
        rhs(&q, t, z, k1);
        for (int i = 0; i < nz; i++) t1[i] = z[i] + 0.5 * dt * k1[i];
        rhs(&q, t + 0.5 * dt, t1, k2);
        for (int i = 0; i < nz; i++) t1[i] = z[i] + 0.5 * dt * k2[i];
        rhs(&q, t + 0.5 * dt, t1, k3);
        for (int i = 0; i < nz; i++) t1[i] = z[i] + dt * k3[i];
        rhs(&q, t + dt, t1, k4);
        for (int i = 0; i < nz; i++) z[i] = z[i] + (dt / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        if (q.outside) return BN_STEP_OUTSIDE;
    }
    for (int i = 0; i < nz; i++)
        if (!isfinite(z[i])) return BN_STEP_FAILED;
    for (int i = 0; i < n_in; i++) x_end[i] = input(&q, h, i);
    memcpy(vec, z, sizeof(double) * nz);
    memcpy(zx, z, sizeof(double) * nz);
    memcpy(zx + nz, x_end, sizeof(double) * n_in);
    /* the outputs in the region of the end (region_of): the zero law's free region unless |y_r| > delta */
    double y_r = z[L->iy] - x_end[L->ir], yd_r = z[n + L->iy] - x_end[L->n_e + L->ir];
    int region = L->nc ? bn_classify(y_r, yd_r, s->law[0], s->law[1], s->law[2]) : 0;
    if (region) {
        bn_region_matrices(s, region, v);
        matvec(s->def->n_lin, nz + n_in, s->OB, zx, out);
    } else {
        matvec(s->def->n_lin, nz + n_in, mats->OB, zx, out);
    }
    return 0;
}
