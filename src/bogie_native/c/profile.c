/*
 * The profile contact law of a law table and the exponential sub-steps of the nonlinear path: the C twins of
 * bogie_core.wheelrail.wheelset.ProfileContactLaw (from_csv, row, components, centred), of
 * bogie_core.wheelrail.polach.translational_forces, of bogie_core.contact.ContactLaw.creep and .gravity, of
 * bogie_core.units.WheelsetUnit._creep_correction and _saturate_outputs and of
 * bogie_core.partition.BlockStepper.step_exponential and exponential_maps. C cannot compute wheel/rail geometry:
 * the table is the unit's input (ProfileContactLaw.to_csv writes it). Tested against the core in
 * tests/native/test_profile_formulas.py and, as a whole, against the pythonfmu unit in test_profile_fmu.py.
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

int bn_law_centred(const bn_law *law, double dy, bn_centred *out)
{
    double lo[BN_LAW_COLS], c0[BN_LAW_COLS], hi[BN_LAW_COLS];
    if (bn_law_row(law, -dy, lo) || bn_law_row(law, 0.0, c0) || bn_law_row(law, dy, hi)) return -1;
    double Q = 0.5 * law->axle_load;
    out->lambda_e = (hi[0] - lo[0]) / (4.0 * dy);
    out->k_gy = -Q * ((hi[2] - hi[1]) - (lo[2] - lo[1])) / (2.0 * dy);
    out->k_gpsi = -Q * law->l_0 * (c0[1] + c0[2]);
    out->f_xi = 0.5 * (c0[3] + c0[4]);
    out->f_eta = 0.5 * (c0[5] + c0[6]);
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

/* ContactLaw.creep and .gravity of the centred law at r = (y_r, y_r', psi, psi'): (F, M, F_g, M_g) */
static void centred_forces(const bn_centred *cl, const bn_law *law, const double *r, double v, double *f)
{
    f[0] = -2.0 * cl->f_eta * (r[1] / v - r[2]);
    f[1] = -2.0 * cl->f_xi * law->l_0 * (cl->lambda_e * r[0] / law->r_0 + law->l_0 * r[3] / v);
    f[2] = -cl->k_gy * r[0];
    f[3] = -cl->k_gpsi * r[2];
}

int bn_law_saturate(const bn_law *law, const bn_centred *cl, const bn_stepper *s, const int *out_nl, double m_w,
                    double I_w, const double *z, const double *x, double v, double v_lin, double *out)
{
    double r[4], k[4], f[4];
    relative(s, z, x, r);
    if (bn_law_components(law, r[0], r[1], r[2], r[3], v, k)) return -1;
    centred_forces(cl, law, r, v_lin, f);
    out[out_nl[BN_NL_YDD]] += (k[0] + k[2] - (f[0] + f[2])) / m_w;
    out[out_nl[BN_NL_PSIDD]] += (k[1] + k[3] - (f[1] + f[3])) / I_w;
    out[out_nl[BN_NL_H]] = -(k[0] + k[2]);
    out[out_nl[BN_NL_FC]] = k[0];
    out[out_nl[BN_NL_MC]] = k[1];
    out[out_nl[BN_NL_FG]] = k[2];
    out[out_nl[BN_NL_MG]] = k[3];
    return 0;
}

typedef struct {
    bn_stepper *s;
    bn_exp_cache *cache;
    const bn_law *law;
    const bn_centred *cl;
    const double *minv, *tol;
    double v, v_lin; /* the law's speed, the linear part's */
    int max_halvings, outside, failed;
    long halvings;
} exp_t;

/* WheelsetUnit._creep_correction of the profile law: its force and moment less the centred law's (creep and
   gravity) at state z and inputs x */
static void residual(exp_t *q, const double *z, const double *x, double *res)
{
    double r[4], k[4], f[4];
    relative(q->s, z, x, r);
    if (bn_law_components(q->law, r[0], r[1], r[2], r[3], q->v, k)) {
        q->outside = 1;
        res[0] = res[1] = 0.0;
        return;
    }
    centred_forces(q->cl, q->law, r, q->v_lin, f);
    res[0] = k[0] + k[2] - (f[0] + f[2]);
    res[1] = k[1] + k[3] - (f[1] + f[3]);
}

/* BlockStepper.exponential_maps of a step of tau at v (the free region's matrices in s), cached. */
static const bn_exp_maps *exp_maps(exp_t *q, double tau)
{
    bn_stepper *s = q->s;
    bn_exp_cache *c = q->cache;
    const bn_layout *L = s->lay;
    int n = L->n, nz = 2 * n, n_in = L->n_in, k = -1;
    for (int i = 0; i < BN_EXP_CACHE; i++)
        if (c->maps[i].valid && c->maps[i].v == q->v_lin && c->maps[i].tau == tau) k = i;
    if (k < 0) {
        double Gam[BN_MAX_NZ * 2 * BN_MAX_NZ], D2[BN_MAX_IN * BN_MAX_IN], D3[BN_MAX_IN * BN_MAX_IN];
        k = 0;
        for (int i = 1; i < BN_EXP_CACHE; i++)
            if (!c->maps[i].valid || c->maps[i].used < c->maps[k].used) k = i;
        bn_exp_maps *m = &c->maps[k];
        m->valid = 0;
        bn_region_matrices(s, 0, q->v_lin);
        if (bn_phi_gamma(s, tau, m->Phi, Gam)) {
            q->failed = 1;
            return NULL;
        }
        bn_matmul(nz, 4 * n, n_in, Gam, s->L, m->GL);
        for (int i = 0; i < nz; i++)
            for (int j = 0; j < n; j++) {
                m->G0[i * n + j] = Gam[i * 4 * n + j] * q->minv[j];
                m->G1[i * n + j] = Gam[i * 4 * n + n + j] * (q->minv[j] / tau);
            }
        /* _shift_matrix: I + tau D + tau^2/2 D^2 + tau^3/6 D^2 D */
        bn_matmul(n_in, n_in, n_in, L->D, L->D, D2);
        bn_matmul(n_in, n_in, n_in, D2, L->D, D3);
        for (int i = 0; i < n_in * n_in; i++)
            m->S[i] = (i % (n_in + 1) == 0 ? 1.0 : 0.0) + tau * L->D[i] + (tau * tau / 2.0) * D2[i]
                      + (tau * tau * tau / 6.0) * D3[i];
        m->v = q->v_lin;
        m->tau = tau;
        m->valid = 1;
    }
    c->maps[k].used = ++c->tick;
    return &c->maps[k];
}

/* step_exponential's advance: w = [z; x_in] at tau from w at 0, halved where the error estimate asks for it */
static void advance(exp_t *q, double *w, double tau, int depth)
{
    const bn_layout *L = q->s->lay;
    int n = L->n, nz = 2 * n, n_in = L->n_in;
    const bn_exp_maps *m = exp_maps(q, tau);
    double r0[2], r1[2], ze[BN_MAX_NZ], x1[BN_MAX_IN], delta[BN_MAX_NZ];
    if (!m) return;
    residual(q, w, w + nz, r0);
    for (int i = 0; i < nz; i++) {
        double acc = 0.0;
        for (int j = 0; j < nz; j++) acc += m->Phi[i * nz + j] * w[j];
        for (int j = 0; j < n_in; j++) acc += m->GL[i * n_in + j] * w[nz + j];
        double g = 0.0;
        for (int j = 0; j < n; j++) g += m->G0[i * n + j] * r0[j];
        ze[i] = acc + g;
    }
    for (int i = 0; i < n_in; i++) {
        double acc = 0.0;
        for (int j = 0; j < n_in; j++) acc += m->S[i * n_in + j] * w[nz + j];
        x1[i] = acc;
    }
    residual(q, ze, x1, r1);
    double err = 0.0, dr[2] = {r1[0] - r0[0], r1[1] - r0[1]};
    for (int i = 0; i < nz; i++) {
        double d = 0.0;
        for (int j = 0; j < n; j++) d += m->G1[i * n + j] * dr[j];
        delta[i] = d;
        double e = fabs(d) / q->tol[i];
        if (e > err || e != e) err = e;
    }
    if (depth < q->max_halvings && err > 1.0) { /* exponential_error */
        q->halvings++;
        advance(q, w, 0.5 * tau, depth + 1);
        advance(q, w, 0.5 * tau, depth + 1);
        return;
    }
    for (int i = 0; i < nz; i++) w[i] = ze[i] + delta[i];
    memcpy(w + nz, x1, sizeof(double) * n_in);
}

int bn_law_exp_step(bn_stepper *s, bn_exp_cache *cache, const bn_law *law, const bn_centred *cl, const double *minv,
                    double *vec, double v, double v_lin, double h, const double *tol, int max_halvings, double *out,
                    double *x_end, long *halvings)
{
    const bn_layout *L = s->lay;
    int nz = 2 * L->n, n_in = L->n_in;
    exp_t q = {.s = s, .cache = cache, .law = law, .cl = cl, .minv = minv, .tol = tol, .v = v, .v_lin = v_lin,
               .max_halvings = max_halvings, .outside = 0, .failed = 0, .halvings = 0};
    double w[BN_MAX_COLS];
    memcpy(w, vec, sizeof(double) * nz);
    bn_x_in(s, vec, w + nz);
    advance(&q, w, h, 0);
    *halvings += q.halvings;
    if (q.outside) return BN_STEP_OUTSIDE;
    for (int i = 0; i < nz; i++)
        if (q.failed || !isfinite(w[i])) return BN_STEP_FAILED;
    memcpy(vec, w, sizeof(double) * nz);
    memcpy(x_end, w + nz, sizeof(double) * n_in);
    if (!cache->ob_valid || cache->ob_v != v_lin) { /* _output_rows of the free region */
        bn_region_matrices(s, 0, v_lin);
        memcpy(cache->OB, s->OB, sizeof(double) * s->def->n_lin * (nz + n_in));
        cache->ob_v = v_lin;
        cache->ob_valid = 1;
    }
    for (int i = 0; i < s->def->n_lin; i++) {
        double acc = 0.0;
        for (int j = 0; j < nz + n_in; j++) acc += cache->OB[i * (nz + n_in) + j] * w[j];
        out[i] = acc;
    }
    return BN_STEP_OK;
}
