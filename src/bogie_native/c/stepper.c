/*
 * Exact stepping of one unit: the C twin of bogie_core.partition.BlockStepper.
 *
 * The matrices come from the generated unit file (the core's own assembly);
 * this file holds only numerical algorithms: the matrix exponential, the step
 * matrix composition, speed interpolation, and the location of flange contact
 * events (region classification and switching functions of the piecewise
 * linear flange law, tested against the core in tests/native).
 */
#include "stepper.h"

#include "assess.h"

#include <math.h>
#include <string.h>

#if (defined(__SSE2__) || defined(_M_X64)) && !defined(BN_NO_SSE2) && !defined(BN_REFERENCE_ARITHMETIC)
#define BN_SSE2 1
#include <emmintrin.h>
#else
#define BN_SSE2 0
#endif

/* The step matrix product in AVX registers where the processor and the system have them (checked once
   when the library loads), with GCC or clang on x86-64; BN_NO_AVX leaves it to SSE2. */
#if BN_SSE2 && defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__)) && !defined(BN_NO_AVX)
#define BN_AVX 1
#include <immintrin.h>
static int bn_avx;
__attribute__((constructor)) static void bn_detect_avx(void)
{
    __builtin_cpu_init();
    bn_avx = __builtin_cpu_supports("avx");
}
#else
#define BN_AVX 0
#endif

/* ---- small dense linear algebra (row-major) ---------------------------------------------------- */
/* C = A B (n x k times k x m; C must not overlap A or B). Each C[i][j] is the sum over l = 0 .. k - 1 in
   order, from 0.0, of A[i][l] B[l][j]. With SSE2 eight (then two) columns of a row are summed at once in
   registers, each lane with the same operations in the same order as the plain loop. */
void bn_matmul(int n, int k, int m, const double *A, const double *B, double *C)
{
#if BN_SSE2
    const int wide = m - m % 8, pairs = m - m % 2;
    for (int i = 0; i < n; i++) {
        const double *a = A + i * k;
        double *c = C + i * m;
        for (int j = 0; j < wide; j += 8) {
            __m128d s0 = _mm_setzero_pd(), s1 = s0, s2 = s0, s3 = s0;
            for (int l = 0; l < k; l++) {
                const __m128d x = _mm_set1_pd(a[l]);
                const double *b = B + l * m + j;
                s0 = _mm_add_pd(s0, _mm_mul_pd(x, _mm_loadu_pd(b)));
                s1 = _mm_add_pd(s1, _mm_mul_pd(x, _mm_loadu_pd(b + 2)));
                s2 = _mm_add_pd(s2, _mm_mul_pd(x, _mm_loadu_pd(b + 4)));
                s3 = _mm_add_pd(s3, _mm_mul_pd(x, _mm_loadu_pd(b + 6)));
            }
            _mm_storeu_pd(c + j, s0);
            _mm_storeu_pd(c + j + 2, s1);
            _mm_storeu_pd(c + j + 4, s2);
            _mm_storeu_pd(c + j + 6, s3);
        }
        for (int j = wide; j < pairs; j += 2) {
            __m128d s0 = _mm_setzero_pd();
            for (int l = 0; l < k; l++) s0 = _mm_add_pd(s0, _mm_mul_pd(_mm_set1_pd(a[l]), _mm_loadu_pd(B + l * m + j)));
            _mm_storeu_pd(c + j, s0);
        }
        for (int j = pairs; j < m; j++) {
            double s0 = 0.0;
            for (int l = 0; l < k; l++) s0 += a[l] * B[l * m + j];
            c[j] = s0;
        }
    }
#else
    for (int i = 0; i < n; i++)
        for (int j = 0; j < m; j++) {
            double s = 0.0;
            for (int l = 0; l < k; l++) s += A[i * k + l] * B[l * m + j];
            C[i * m + j] = s;
        }
#endif
}

static void matvec(int n, int m, const double *A, const double *x, double *y)
{
    for (int i = 0; i < n; i++) {
        double s = 0.0;
        for (int j = 0; j < m; j++) s += A[i * m + j] * x[j];
        y[i] = s;
    }
}

/* Solve Q X = P in place (X into P), n x n, partial pivoting; Q is destroyed. */
static int solve(int n, double *Q, double *P)
{
    for (int c = 0; c < n; c++) {
        int piv = c;
        for (int r = c + 1; r < n; r++)
            if (fabs(Q[r * n + c]) > fabs(Q[piv * n + c])) piv = r;
        if (Q[piv * n + c] == 0.0) return -1;
        if (piv != c)
            for (int j = 0; j < n; j++) {
                double t = Q[c * n + j]; Q[c * n + j] = Q[piv * n + j]; Q[piv * n + j] = t;
                t = P[c * n + j]; P[c * n + j] = P[piv * n + j]; P[piv * n + j] = t;
            }
        for (int r = c + 1; r < n; r++) {
            double f = Q[r * n + c] / Q[c * n + c];
            if (f == 0.0) continue;
            for (int j = c; j < n; j++) Q[r * n + j] -= f * Q[c * n + j];
            for (int j = 0; j < n; j++) P[r * n + j] -= f * P[c * n + j];
        }
    }
    for (int c = n - 1; c >= 0; c--)
        for (int j = 0; j < n; j++) {
            double s = P[c * n + j];
            for (int l = c + 1; l < n; l++) s -= Q[c * n + l] * P[l * n + j];
            P[c * n + j] = s / Q[c * n + c];
        }
    return 0;
}

/* Diagonal similarity B = D^-1 A D by powers of 2 (Parlett-Reinsch, as LAPACK's dgebal without permutations):
   exact, and it keeps the scaling and squaring below accurate for badly scaled matrices (the 20 Hz low-pass). */
static void balance(int n, double *A, double *d)
{
    for (int i = 0; i < n; i++) d[i] = 1.0;
    for (int pass = 0, done = 0; !done && pass < 100; pass++) {
        done = 1;
        for (int i = 0; i < n; i++) {
            double c = 0.0, r = 0.0;
            for (int j = 0; j < n; j++)
                if (j != i) {
                    c += fabs(A[j * n + i]);
                    r += fabs(A[i * n + j]);
                }
            if (c == 0.0 || r == 0.0) continue;
            double g = r / 2.0, f = 1.0, total = c + r;
            while (c < g) {
                f *= 2.0;
                c *= 4.0;
            }
            g = r * 2.0;
            while (c >= g) {
                f /= 2.0;
                c /= 4.0;
            }
            if ((c + r) / f < 0.95 * total) {
                done = 0;
                d[i] *= f;
                for (int j = 0; j < n; j++) {
                    A[i * n + j] /= f;
                    A[j * n + i] *= f;
                }
            }
        }
    }
}

/* e^A by balancing, then scaling and squaring with the degree-13 Pade approximant (Higham 2005), n <= BN_MAX_AUG. */
int bn_expm(int n, const double *A_in, double *out)
{
    static const double b[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
                                 1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0,
                                 33522128640.0, 1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0};
    double S[BN_MAX_AUG * BN_MAX_AUG], A2[BN_MAX_AUG * BN_MAX_AUG], A4[BN_MAX_AUG * BN_MAX_AUG],
        A6[BN_MAX_AUG * BN_MAX_AUG], U[BN_MAX_AUG * BN_MAX_AUG], V[BN_MAX_AUG * BN_MAX_AUG],
        T[BN_MAX_AUG * BN_MAX_AUG], A[BN_MAX_AUG * BN_MAX_AUG], dg[BN_MAX_AUG];
    int nn = n * n, s = 0;
    if (n <= 0) return 0;
    if (n > BN_MAX_AUG) return -1;
    for (int k = 0; k < nn; k++)
        if (!isfinite(A_in[k])) return -1;
    memcpy(A, A_in, sizeof(double) * nn);
    balance(n, A, dg);
    double norm = 0.0;
    for (int j = 0; j < n; j++) {
        double c = 0.0;
        for (int i = 0; i < n; i++) c += fabs(A[i * n + j]);
        if (c > norm) norm = c;
    }
    if (!(norm <= 1e300)) return -1;
    if (norm > 5.371920351148152) s = (int)ceil(log2(norm / 5.371920351148152));
    if (s < 0) s = 0;
    double scale = ldexp(1.0, -s);
    for (int k = 0; k < nn; k++) S[k] = A[k] * scale;
    bn_matmul(n, n, n, S, S, A2);
    bn_matmul(n, n, n, A2, A2, A4);
    bn_matmul(n, n, n, A4, A2, A6);
    for (int k = 0; k < nn; k++) T[k] = b[13] * A6[k] + b[11] * A4[k] + b[9] * A2[k];
    bn_matmul(n, n, n, A6, T, U);
    for (int k = 0; k < nn; k++) U[k] += b[7] * A6[k] + b[5] * A4[k] + b[3] * A2[k];
    for (int i = 0; i < n; i++) U[i * n + i] += b[1];
    bn_matmul(n, n, n, S, U, T); /* T = U (odd part) */
    for (int k = 0; k < nn; k++) U[k] = b[12] * A6[k] + b[10] * A4[k] + b[8] * A2[k];
    bn_matmul(n, n, n, A6, U, V);
    for (int k = 0; k < nn; k++) V[k] += b[6] * A6[k] + b[4] * A4[k] + b[2] * A2[k];
    for (int i = 0; i < n; i++) V[i * n + i] += b[0];
    /* (V - U)^-1 (V + U) */
    for (int k = 0; k < nn; k++) {
        A2[k] = V[k] - T[k];
        out[k] = V[k] + T[k];
    }
    if (solve(n, A2, out)) return -1;
    for (int q = 0; q < s; q++) {
        bn_matmul(n, n, n, out, out, A4);
        memcpy(out, A4, sizeof(double) * nn);
    }
    for (int i = 0; i < n; i++) /* e^A = D e^B D^-1 */
        for (int j = 0; j < n; j++) out[i * n + j] *= dg[i] / dg[j];
    return 0;
}

/* ---- the flange law's regions and the Hermite bounds (bogie_core.partition) ------------------------ */
double bn_hermite_max(double p0, double m0, double p1, double m1, double tau)
{
    double lo, hi; /* partition.hermite_max is the max of partition.hermite_extrema (same arithmetic) */
    bn_hermite_extrema(p0, m0, p1, m1, tau, &lo, &hi);
    return hi;
}

int bn_classify(double y_r, double yd_r, double k_r, double c_r, double delta)
{
    if (y_r > delta && k_r * (y_r - delta) + c_r * yd_r > 0) return 1;
    if (y_r < -delta && k_r * (y_r + delta) + c_r * yd_r < 0) return -1;
    return 0;
}

static int classify3(const bn_stepper *s, const double *sw)
{
    return bn_classify(sw[0], sw[1], s->law[0], s->law[1], s->law[2]);
}

static int suspect(const bn_stepper *s, int side, const double *a, const double *b, double tau)
{
    double kr = s->law[0], cr = s->law[1], delta = s->law[2], gm = s->def->graze_margin;
    double y0 = a[0], v0 = a[1], c0 = a[2], y1 = b[0], v1 = b[1], c1 = b[2];
    if (side == 0) {
        double reach = fmax(fabs(y0), fabs(y1)) + (4.0 / 27.0) * tau * (fabs(v0) + fabs(v1));
        if (reach <= delta + gm) return 0;
        for (int k = 0; k < 2; k++) {
            double sg = k == 0 ? 1.0 : -1.0;
            if (bn_hermite_max(sg * y0, sg * v0, sg * y1, sg * v1, tau) > delta + gm &&
                (cr == 0.0 ||
                 bn_hermite_max(kr * (sg * y0 - delta) + cr * sg * v0, sg * (kr * v0 + cr * c0),
                                kr * (sg * y1 - delta) + cr * sg * v1, sg * (kr * v1 + cr * c1), tau) > kr * gm))
                return 1;
        }
        return 0;
    }
    double sg = (double)side;
    double f0 = kr * (sg * y0 - delta) + cr * sg * v0, f1 = kr * (sg * y1 - delta) + cr * sg * v1;
    double d0 = sg * (kr * v0 + cr * c0), d1 = sg * (kr * v1 + cr * c1);
    if (fmin(f0, f1) - (4.0 / 27.0) * tau * (fabs(d0) + fabs(d1)) >= -kr * gm) return 0;
    return -bn_hermite_max(-f0, -d0, -f1, -d1, tau) < -kr * gm;
}

static int clear(const bn_stepper *s, int side, const double *chk, double h)
{
    double y0 = chk[0], v0 = chk[1], a0 = chk[2], ym = chk[3], vm = chk[4], am = chk[5];
    double y1 = chk[6], v1 = chk[7], a1 = chk[8];
    double kr = s->law[0], cr = s->law[1], d = s->law[2];
    if (side == 0) /* BlockStepper._free_clear */
        return fmax(fmax(fabs(y0), fabs(ym)), fabs(y1)) + (2.0 / 27.0) * h * (fabs(v0) + 2.0 * fabs(vm) + fabs(v1)) <= d;
    double c = (4.0 / 27.0) * (0.5 * h), sg = (double)side;
    double f0 = kr * (sg * y0 - d) + cr * sg * v0, fm = kr * (sg * ym - d) + cr * sg * vm;
    double f1 = kr * (sg * y1 - d) + cr * sg * v1;
    double slope = fabs(kr * v0 + cr * a0) + 2.0 * fabs(kr * vm + cr * am) + fabs(kr * v1 + cr * a1);
    if (fmin(fmin(f0, fm), f1) - c * slope < 0.0 || sg * ym <= d || sg * y1 <= d) return 0;
    return 1;
}

/* ---- region matrices, flows and step matrices --------------------------------------------------- */
static void region_mats(bn_stepper *s, int region, double v)
{
    const bn_layout *L = s->lay;
    int nz = 2 * L->n, cols = nz + L->n_in;
    memset(s->A, 0, sizeof(double) * nz * nz);
    memset(s->L, 0, sizeof(double) * 2 * nz * L->n_in);
    memset(s->OB, 0, sizeof(double) * s->def->n_lin * cols);
    memset(s->SW, 0, sizeof(double) * 3 * L->nc * cols);
    s->def->matrices(s->variant, L->nc ? region + 1 : 0, s->p, v, s->A, s->L, s->OB, s->SW, s->law);
}

/* Phi (nz x nz) and Gam (nz x 4n) of e^{aug tau}, aug from s->A (Van Loan, bogie_core.discrete). */
static int phi_gamma(bn_stepper *s, double tau, double *Phi, double *Gam)
{
    int n = s->lay->n, nz = 2 * n, d = nz + 4 * n;
    double aug[BN_MAX_AUG * BN_MAX_AUG], ex[BN_MAX_AUG * BN_MAX_AUG];
    memset(aug, 0, sizeof(double) * d * d);
    for (int i = 0; i < nz; i++)
        for (int j = 0; j < nz; j++) aug[i * d + j] = s->A[i * nz + j] * tau;
    for (int i = 0; i < n; i++) aug[(n + i) * d + nz + i] = tau;
    for (int k = 0; k < 3; k++)
        for (int i = 0; i < n; i++) aug[(nz + k * n + i) * d + nz + (k + 1) * n + i] = tau;
    if (bn_expm(d, aug, ex)) return -1;
    for (int i = 0; i < nz; i++) {
        memcpy(Phi + i * nz, ex + i * d, sizeof(double) * nz);
        memcpy(Gam + i * 4 * n, ex + i * d + nz, sizeof(double) * 4 * n);
    }
    return 0;
}

/* F = [[Phi, Gam L], [0, S(tau)]]: [z; x_in] at tau from [z; x_in] at 0, (nz + n_in)^2. */
static int flow(bn_stepper *s, double tau, double *F)
{
    const bn_layout *L = s->lay;
    int n = L->n, nz = 2 * n, ni = L->n_in, m = nz + ni;
    double Phi[BN_MAX_NZ * BN_MAX_NZ], Gam[BN_MAX_NZ * 2 * BN_MAX_NZ], G[BN_MAX_NZ * BN_MAX_IN];
    memset(F, 0, sizeof(double) * m * m);
    if (nz) {
        if (phi_gamma(s, tau, Phi, Gam)) return -1;
        bn_matmul(nz, 4 * n, ni, Gam, s->L, G);
        for (int i = 0; i < nz; i++) {
            memcpy(F + i * m, Phi + i * nz, sizeof(double) * nz);
            memcpy(F + i * m + nz, G + i * ni, sizeof(double) * ni);
        }
    }
    /* S = I + tau D + tau^2/2 D^2 + tau^3/6 D^2 D */
    const double *D = L->D;
    double *D2 = s->work1, *D3 = s->work2;
    bn_matmul(ni, ni, ni, D, D, D2);
    bn_matmul(ni, ni, ni, D2, D, D3);
    double c2 = tau * tau / 2, c3 = tau * tau * tau / 6;
    for (int i = 0; i < ni; i++)
        for (int j = 0; j < ni; j++)
            F[(nz + i) * m + nz + j] = (i == j ? 1.0 : 0.0) + tau * D[i * ni + j] + c2 * D2[i * ni + j] + c3 * D3[i * ni + j];
    return 0;
}

static int rows_of(const bn_stepper *s)
{
    return 2 * s->lay->n + s->def->n_lin + 9 * s->lay->nc + 4 * s->def->n_trk;
}

/* TR = [R; R G] over [z; x_in]: the tracked outputs' rows R of OB and their rates with the generator
   G = [[A, E L0], [0, D]] of the current region (BlockStepper.generator), into s->TR. */
static void tracked_rows(bn_stepper *s)
{
    const bn_layout *L = s->lay;
    int n = L->n, nz = 2 * n, ni = L->n_in, m = nz + ni, k = s->def->n_trk;
    for (int t = 0; t < k; t++) {
        const double *R = s->OB + s->def->trk[t] * m;
        double *rate = s->TR + (k + t) * m;
        memcpy(s->TR + t * m, R, sizeof(double) * m);
        for (int j = 0; j < nz; j++) {
            double acc = 0.0;
            for (int l = 0; l < nz; l++) acc += R[l] * s->A[l * nz + j];
            rate[j] = acc;
        }
        for (int c = 0; c < ni; c++) {
            double acc = 0.0;
            for (int l = n; l < nz; l++) acc += R[l] * s->L[(l - n) * ni + c];
            for (int l = 0; l < ni; l++) acc += R[nz + l] * L->D[l * ni + c];
            rate[nz + c] = acc;
        }
    }
}

void bn_extrema(const bn_stepper *s, double *lo, double *hi)
{
    int k = s->def->n_trk;
    for (int j = 0; j < k; j++) {
        double best_lo = HUGE_VAL, best_hi = -HUGE_VAL, p_lo, p_hi;
        for (int q = 0; q < s->n_pieces; q++) {
            bn_hermite_extrema(s->piece_a[q][j], s->piece_a[q][k + j], s->piece_b[q][j], s->piece_b[q][k + j],
                               s->piece_tau[q], &p_lo, &p_hi);
            if (p_lo < best_lo) best_lo = p_lo;
            if (p_hi > best_hi) best_hi = p_hi;
        }
        lo[j] = best_lo;
        hi[j] = best_hi;
    }
}

static bn_entry *step_matrix(bn_stepper *s, int region, double v, double h)
{
    const bn_layout *L = s->lay;
    int nz = 2 * L->n, ni = L->n_in, m = nz + ni, ne = L->n_ext, cols = nz + ne, rows = rows_of(s);
    int no = s->def->n_lin, nt = s->def->n_trk;
    for (int q = 0; q <= BN_CACHE; q++) { /* the last entry found first, then all in order: keys are unique */
        int k = q ? q - 1 : s->last;
        bn_entry *e = &s->cache[k];
        if ((q == 0 || k != s->last) && e->valid && e->region == region && e->v == v && e->h == h) {
            e->used = ++s->tick;
            s->last = k;
            return e;
        }
    }
    bn_entry *e = &s->cache[0];
    for (int k = 1; k < BN_CACHE; k++)
        if (!s->cache[k].valid || s->cache[k].used < e->used) e = &s->cache[k];
    region_mats(s, region, v);
    double *F = s->F, *Fh = s->Fh, *R = s->R;
    if (flow(s, h, F)) return NULL;
    /* R = [F[:nz]; OB F; SW; SW F(h/2); SW F] over [z; x_in] */
    memcpy(R, F, sizeof(double) * nz * m);
    bn_matmul(no, m, m, s->OB, F, R + nz * m);
    if (L->nc) {
        double *sw = R + (nz + no) * m;
        memcpy(sw, s->SW, sizeof(double) * 3 * m);
        if (flow(s, 0.5 * h, Fh)) return NULL;
        bn_matmul(3, m, m, s->SW, Fh, sw + 3 * m);
        bn_matmul(3, m, m, s->SW, F, sw + 6 * m);
    }
    if (nt) { /* tracked values and rates at 0 and at h */
        double *tr = R + (nz + no + 9 * L->nc) * m;
        tracked_rows(s);
        memcpy(tr, s->TR, sizeof(double) * 2 * nt * m);
        bn_matmul(2 * nt, m, m, s->TR, F, tr + 2 * nt * m);
    }
    /* T = R E, E = blockdiag(I, P): over vec = [z, ext], in panels of four rows (product) */
    memset(e->T, 0, sizeof(double) * (size_t)((rows + 3) / 4 * 4 * cols));
    for (int i = 0; i < rows; i++) {
        double *t = e->T + (i / 4) * 4 * cols + i % 4;
        for (int j = 0; j < nz; j++) t[4 * j] = R[i * m + j];
        for (int j = 0; j < ne; j++) {
            double acc = 0.0;
            for (int l = 0; l < ni; l++) acc += R[i * m + nz + l] * L->P[l * ne + j];
            t[4 * (nz + j)] = acc;
        }
    }
    e->region = region;
    e->v = v;
    e->h = h;
    e->valid = 1;
    e->used = ++s->tick;
    s->last = (int)(e - s->cache);
    return e;
}

void bn_stepper_clear(bn_stepper *s)
{
    for (int k = 0; k < BN_CACHE; k++) s->cache[k].valid = 0;
}

void bn_stepper_law(bn_stepper *s)
{
    region_mats(s, 0, s->def->v_port >= 0 ? 55.0 : 1.0); /* the law does not depend on v */
}

void bn_region_matrices(bn_stepper *s, int region, double v) { region_mats(s, region, v); }

int bn_phi_gamma(bn_stepper *s, double tau, double *Phi, double *Gam) { return phi_gamma(s, tau, Phi, Gam); }

void bn_x_in(const bn_stepper *s, const double *vec, double *x)
{
    matvec(s->lay->n_in, s->lay->n_ext, s->lay->P, vec + 2 * s->lay->n, x);
}

int bn_region_now(const bn_stepper *s, const double *vec)
{
    const bn_layout *L = s->lay;
    if (!L->nc) return 0;
    double rel[2];
    matvec(2, 2 * L->n + L->n_ext, L->REL, vec, rel);
    return bn_classify(rel[0], rel[1], s->law[0], s->law[1], s->law[2]);
}

void bn_outputs_now(bn_stepper *s, const double *vec, int region, double v, double *out)
{
    const bn_layout *L = s->lay;
    int nz = 2 * L->n, m = nz + L->n_in;
    double zx[BN_MAX_COLS];
    memcpy(zx, vec, sizeof(double) * nz);
    bn_x_in(s, vec, zx + nz);
    region_mats(s, region, v);
    matvec(s->def->n_lin, m, s->OB, zx, out);
}

/* ---- slow path: flange events inside a step ------------------------------------------------------ */
typedef struct {
    double tau, z[BN_MAX_NZ], x[BN_MAX_IN], sw[3];
    int region;
} probe_t;

typedef struct {
    bn_stepper *s;
    int region;
    double z0[BN_MAX_NZ], x0[BN_MAX_IN], d1[BN_MAX_IN], d2[BN_MAX_IN], d3[BN_MAX_IN], lx[2 * BN_MAX_NZ];
    double A[BN_MAX_NZ * BN_MAX_NZ], SW[3 * BN_MAX_COLS], TR[2 * BN_MAX_TRK * BN_MAX_COLS];
    int fail;
} prober_t;

static void prober_init(prober_t *pr, bn_stepper *s, const double *z, const double *x, int region, double v)
{
    const bn_layout *L = s->lay;
    int nz = 2 * L->n, ni = L->n_in;
    pr->s = s;
    pr->region = region;
    pr->fail = 0;
    memcpy(pr->z0, z, sizeof(double) * nz);
    memcpy(pr->x0, x, sizeof(double) * ni);
    region_mats(s, region, v);
    memcpy(pr->A, s->A, sizeof(double) * nz * nz);
    memcpy(pr->SW, s->SW, sizeof(double) * 3 * (nz + ni));
    if (s->def->n_trk) {
        tracked_rows(s);
        memcpy(pr->TR, s->TR, sizeof(double) * 2 * s->def->n_trk * (nz + ni));
    }
    matvec(ni, ni, L->D, pr->x0, pr->d1);
    matvec(ni, ni, L->D, pr->d1, pr->d2);
    matvec(ni, ni, L->D, pr->d2, pr->d3);
    matvec(2 * nz, ni, s->L, pr->x0, pr->lx);
}

static void probe(prober_t *pr, double tau, probe_t *p)
{
    bn_stepper *s = pr->s;
    const bn_layout *L = s->lay;
    int n = L->n, nz = 2 * n, ni = L->n_in;
    double zx[BN_MAX_COLS];
    p->tau = tau;
    if (tau == 0.0) {
        memcpy(p->z, pr->z0, sizeof(double) * nz);
        memcpy(p->x, pr->x0, sizeof(double) * ni);
    } else {
        double Phi[BN_MAX_NZ * BN_MAX_NZ], Gam[BN_MAX_NZ * 2 * BN_MAX_NZ], a[BN_MAX_NZ], b[BN_MAX_NZ];
        memcpy(s->A, pr->A, sizeof(double) * nz * nz);
        if (phi_gamma(s, tau, Phi, Gam)) pr->fail = 1;
        matvec(nz, nz, Phi, pr->z0, a);
        matvec(nz, 4 * n, Gam, pr->lx, b);
        for (int i = 0; i < nz; i++) p->z[i] = a[i] + b[i];
        for (int i = 0; i < ni; i++)
            p->x[i] = pr->x0[i] + tau * (pr->d1[i] + tau * (0.5 * pr->d2[i] + (tau / 6.0) * pr->d3[i]));
    }
    memcpy(zx, p->z, sizeof(double) * nz);
    memcpy(zx + nz, p->x, sizeof(double) * ni);
    matvec(3, nz + ni, pr->SW, zx, p->sw);
    p->region = classify3(s, p->sw);
}

/* switching function g (< 0 in region) and dg/dtau for the change lo -> hi */
static void switching(const bn_stepper *s, int region, const probe_t *lo, const probe_t *hi, const probe_t *p,
                      double *g, double *dg)
{
    double kr = s->law[0], cr = s->law[1], delta = s->law[2];
    if (region == 0) {
        double sg = (double)hi->region;
        if (sg * lo->sw[0] - delta <= 0.0) {
            *g = sg * p->sw[0] - delta;
            *dg = sg * p->sw[1];
        } else {
            *g = kr * (sg * p->sw[0] - delta) + cr * sg * p->sw[1];
            *dg = sg * (kr * p->sw[1] + cr * p->sw[2]);
        }
        return;
    }
    double sg = (double)region;
    *g = -(kr * (sg * p->sw[0] - delta) + cr * sg * p->sw[1]);
    *dg = -sg * (kr * p->sw[1] + cr * p->sw[2]);
}

static void locate(prober_t *pr, probe_t lo, probe_t hi, double tol, probe_t *out)
{
    const bn_stepper *s = pr->s;
    int region = pr->region;
    probe_t lo0 = lo, hi0 = hi, p;
    double g_lo, g_hi, d;
    switching(s, region, &lo0, &hi0, &lo, &g_lo, &d);
    switching(s, region, &lo0, &hi0, &hi, &g_hi, &d);
    double tau = g_hi > g_lo ? lo.tau + (hi.tau - lo.tau) * (-g_lo) / (g_hi - g_lo) : 0.5 * (lo.tau + hi.tau);
    double width_prev = hi.tau - lo.tau;
    int stall = 0;
    for (int it = 0; it < 200; it++) {
        double a = lo.tau + 0.25 * tol, b = hi.tau - 0.25 * tol;
        if (!(tau >= a)) tau = a;
        if (!(tau <= b)) tau = b;
        probe(pr, tau, &p);
        if (p.region == region) lo = p; else hi = p;
        double width = hi.tau - lo.tau;
        if (width <= tol) break;
        stall = width > 0.5 * width_prev ? stall + 1 : 0;
        width_prev = width;
        double gv, gd;
        switching(s, region, &lo0, &hi0, &p, &gv, &gd);
        double newton = gd != 0.0 ? tau - gv / gd : NAN;
        if (stall < 3 && lo.tau < newton && newton < hi.tau)
            tau = newton + (newton > tau ? 0.5 * tol : -0.5 * tol);
        else {
            tau = 0.5 * (lo.tau + hi.tau);
            stall = 0;
        }
    }
    *out = hi;
}

static int examine(prober_t *pr, const probe_t *a, const probe_t *b, int depth, double tol, probe_t *event)
{
    if (b->region != pr->region) {
        locate(pr, *a, *b, tol, event);
        return 1;
    }
    if (depth >= pr->s->def->max_refine || !suspect(pr->s, pr->region, a->sw, b->sw, b->tau - a->tau)) return 0;
    probe_t m;
    probe(pr, 0.5 * (a->tau + b->tau), &m);
    return examine(pr, a, &m, depth + 1, tol, event) || examine(pr, &m, b, depth + 1, tol, event);
}

static int step_with_events(bn_stepper *s, double *z, double *x, int *region, double v, double h, double *out,
                            int *events)
{
    const bn_layout *L = s->lay;
    int nz = 2 * L->n, ni = L->n_in;
    double t_done = 0.0, tol = s->def->event_rtol * h;
    prober_t pr;
    probe_t start, end, mid, event;
    *events = 0;
    s->n_pieces = 0;
    for (;;) {
        double rest = h - t_done;
        prober_init(&pr, s, z, x, *region, v);
        probe(&pr, 0.0, &start);
        probe(&pr, rest, &end);
        probe(&pr, 0.5 * end.tau, &mid);
        int found = examine(&pr, &start, &mid, 0, tol, &event) || examine(&pr, &mid, &end, 0, tol, &event);
        if (pr.fail) return BN_STEP_FAILED;
        if (s->def->n_trk && s->n_pieces < BN_MAX_PIECES) { /* one-sided values and rates of this piece */
            const probe_t *stop = found ? &event : &end;
            double zx[BN_MAX_COLS];
            int q = s->n_pieces++, k2 = 2 * s->def->n_trk;
            s->piece_tau[q] = stop->tau;
            memcpy(zx, start.z, sizeof(double) * nz);
            memcpy(zx + nz, start.x, sizeof(double) * ni);
            matvec(k2, nz + ni, pr.TR, zx, s->piece_a[q]);
            memcpy(zx, stop->z, sizeof(double) * nz);
            memcpy(zx + nz, stop->x, sizeof(double) * ni);
            matvec(k2, nz + ni, pr.TR, zx, s->piece_b[q]);
        }
        if (!found) {
            double zx[BN_MAX_COLS];
            memcpy(zx, end.z, sizeof(double) * nz);
            memcpy(zx + nz, end.x, sizeof(double) * ni);
            region_mats(s, *region, v);
            matvec(s->def->n_lin, nz + ni, s->OB, zx, out);
            memcpy(z, end.z, sizeof(double) * nz);
            return BN_STEP_OK;
        }
        if (++*events > s->def->max_events) return BN_STEP_TOO_MANY_EVENTS;
        memcpy(z, event.z, sizeof(double) * nz);
        memcpy(x, event.x, sizeof(double) * ni);
        *region = event.region;
        t_done += event.tau;
    }
}

/* ---- one step ------------------------------------------------------------------------------------ */
/* res = T vec, four rows at a time, with four partial sums per row: column j in sum j mod 4, the last
   cols mod 4 columns in sum 0, then (s0 + s1) + (s2 + s3). A step's cost is mostly this product: four
   rows with four sums each are sixteen independent additions in flight, where one row's sums would wait
   on each other. Every row's arithmetic and its order are the same with AVX (a panel's four rows in one
   register), with SSE2 (two registers), without either (BN_NO_SSE2) and in the plain row-by-row loop
   (BN_REFERENCE_ARITHMETIC), so all of them give the same bits. */
#if BN_AVX
__attribute__((target("avx"))) static void product_rows_avx(int rows, int cols, const double *T, const double *vec,
                                                           double *res)
{
    int tail = cols - cols % 4;
    for (int b = 0; b < rows; b += 4) {
        const double *p = T + b * cols;
        __m256d a0 = _mm256_setzero_pd(), a1 = a0, a2 = a0, a3 = a0; /* sum j mod 4 of rows b .. b + 3 */
        int j = 0;
        for (; j < tail; j += 4) {
            const double *q = p + 4 * j;
            a0 = _mm256_add_pd(a0, _mm256_mul_pd(_mm256_loadu_pd(q), _mm256_broadcast_sd(vec + j)));
            a1 = _mm256_add_pd(a1, _mm256_mul_pd(_mm256_loadu_pd(q + 4), _mm256_broadcast_sd(vec + j + 1)));
            a2 = _mm256_add_pd(a2, _mm256_mul_pd(_mm256_loadu_pd(q + 8), _mm256_broadcast_sd(vec + j + 2)));
            a3 = _mm256_add_pd(a3, _mm256_mul_pd(_mm256_loadu_pd(q + 12), _mm256_broadcast_sd(vec + j + 3)));
        }
        for (; j < cols; j++)
            a0 = _mm256_add_pd(a0, _mm256_mul_pd(_mm256_loadu_pd(p + 4 * j), _mm256_broadcast_sd(vec + j)));
        _mm256_storeu_pd(res + b, _mm256_add_pd(_mm256_add_pd(a0, a1), _mm256_add_pd(a2, a3)));
    }
}
#endif
#if BN_SSE2
static void product_rows(int rows, int cols, const double *T, const double *vec, double *res)
{
#if BN_AVX
    if (bn_avx) {
        product_rows_avx(rows, cols, T, vec, res);
        return;
    }
#endif
    int tail = cols - cols % 4;
    for (int b = 0; b < rows; b += 4) {
        const double *p = T + b * cols;
        __m128d x0 = _mm_setzero_pd(), x1 = x0, x2 = x0, x3 = x0, y0 = x0, y1 = x0, y2 = x0, y3 = x0;
        int j = 0;
        for (; j < tail; j += 4) { /* x: rows b, b + 1; y: rows b + 2, b + 3 */
            const double *q = p + 4 * j;
            __m128d v0 = _mm_set1_pd(vec[j]), v1 = _mm_set1_pd(vec[j + 1]), v2 = _mm_set1_pd(vec[j + 2]),
                    v3 = _mm_set1_pd(vec[j + 3]);
            x0 = _mm_add_pd(x0, _mm_mul_pd(_mm_loadu_pd(q), v0));
            y0 = _mm_add_pd(y0, _mm_mul_pd(_mm_loadu_pd(q + 2), v0));
            x1 = _mm_add_pd(x1, _mm_mul_pd(_mm_loadu_pd(q + 4), v1));
            y1 = _mm_add_pd(y1, _mm_mul_pd(_mm_loadu_pd(q + 6), v1));
            x2 = _mm_add_pd(x2, _mm_mul_pd(_mm_loadu_pd(q + 8), v2));
            y2 = _mm_add_pd(y2, _mm_mul_pd(_mm_loadu_pd(q + 10), v2));
            x3 = _mm_add_pd(x3, _mm_mul_pd(_mm_loadu_pd(q + 12), v3));
            y3 = _mm_add_pd(y3, _mm_mul_pd(_mm_loadu_pd(q + 14), v3));
        }
        for (; j < cols; j++) {
            const double *q = p + 4 * j;
            __m128d v0 = _mm_set1_pd(vec[j]);
            x0 = _mm_add_pd(x0, _mm_mul_pd(_mm_loadu_pd(q), v0));
            y0 = _mm_add_pd(y0, _mm_mul_pd(_mm_loadu_pd(q + 2), v0));
        }
        _mm_storeu_pd(res + b, _mm_add_pd(_mm_add_pd(x0, x1), _mm_add_pd(x2, x3)));
        _mm_storeu_pd(res + b + 2, _mm_add_pd(_mm_add_pd(y0, y1), _mm_add_pd(y2, y3)));
    }
}
#elif defined(BN_REFERENCE_ARITHMETIC)
static void product_rows(int rows, int cols, const double *T, const double *vec, double *res)
{
    int tail = cols - cols % 4;
    for (int i = 0; i < rows; i++) { /* one row at a time: the order whose bits the panels give */
        const double *t = T + (i / 4) * 4 * cols + i % 4;
        double a0 = 0.0, a1 = 0.0, a2 = 0.0, a3 = 0.0;
        int j = 0;
        for (; j < tail; j += 4) {
            a0 += t[4 * j] * vec[j];
            a1 += t[4 * (j + 1)] * vec[j + 1];
            a2 += t[4 * (j + 2)] * vec[j + 2];
            a3 += t[4 * (j + 3)] * vec[j + 3];
        }
        for (; j < cols; j++) a0 += t[4 * j] * vec[j];
        res[i] = (a0 + a1) + (a2 + a3);
    }
}
#else
static void product_rows(int rows, int cols, const double *T, const double *vec, double *res)
{
    int tail = cols - cols % 4;
    for (int b = 0; b < rows; b += 4) {
        const double *p = T + b * cols;
        double a[4][4] = {{0.0}}; /* a[lane][row in the panel] */
        int j = 0;
        for (; j < tail; j++)
            for (int r = 0; r < 4; r++) a[j % 4][r] += p[4 * j + r] * vec[j];
        for (; j < cols; j++)
            for (int r = 0; r < 4; r++) a[0][r] += p[4 * j + r] * vec[j];
        for (int r = 0; r < 4; r++) res[b + r] = (a[0][r] + a[1][r]) + (a[2][r] + a[3][r]);
    }
}
#endif

/* res (rows padded to a multiple of four) = the step matrix of e times vec = [z; ext] */
static int product(bn_stepper *s, bn_entry *e, const double *vec, double *res)
{
    if (!e) return -1;
    product_rows(rows_of(s), 2 * s->lay->n + s->lay->n_ext, e->T, vec, res);
    return 0;
}

int bn_step(bn_stepper *s, double *vec, int *region, double v, double h, double *out, int *events)
{
    const bn_layout *L = s->lay;
    int nz = 2 * L->n, no = s->def->n_lin, rows = rows_of(s), nt = s->def->n_trk;
    double res[BN_MAX_ROWS4];
    *events = 0;
    if (!s->has_v_last || v == s->v_last || s->def->v_port < 0) {
        if (product(s, step_matrix(s, *region, v, h), vec, res)) return BN_STEP_FAILED;
    } else {
        bn_entry *hit = NULL;
        for (int k = 0; k < BN_CACHE; k++)
            if (s->cache[k].valid && s->cache[k].region == *region && s->cache[k].v == v && s->cache[k].h == h)
                hit = &s->cache[k];
        if (hit) {
            if (product(s, hit, vec, res)) return BN_STEP_FAILED;
        } else { /* interpolation in 1/v between grid nodes (BlockStepper._fast) */
            double g = log1p(s->def->speed_grid), rb[BN_MAX_ROWS4];
            double j = floor(log(v) / g), va = exp(j * g), vb = exp((j + 1) * g);
            if (product(s, step_matrix(s, *region, va, h), vec, res)) return BN_STEP_FAILED;
            if (product(s, step_matrix(s, *region, vb, h), vec, rb)) return BN_STEP_FAILED;
            double w = (1.0 / v - 1.0 / va) / (1.0 / vb - 1.0 / va);
            for (int i = 0; i < rows; i++) res[i] = res[i] + w * (rb[i] - res[i]);
        }
    }
    s->v_last = v;
    s->has_v_last = 1;
    for (int i = 0; i < rows; i++)
        if (!isfinite(res[i])) return BN_STEP_FAILED;
    if (L->nc) {
        const double *chk = res + nz + no;
        if (!clear(s, *region, chk, h)) {
            if (classify3(s, chk + 6) != *region || classify3(s, chk + 3) != *region ||
                suspect(s, *region, chk, chk + 3, 0.5 * h) || suspect(s, *region, chk + 3, chk + 6, 0.5 * h)) {
                double z[BN_MAX_NZ], x[BN_MAX_IN];
                memcpy(z, vec, sizeof(double) * nz);
                bn_x_in(s, vec, x);
                int rc = step_with_events(s, z, x, region, v, h, out, events);
                if (rc != BN_STEP_OK) return rc;
                for (int i = 0; i < nz; i++)
                    if (!isfinite(z[i])) return BN_STEP_FAILED;
                memcpy(vec, z, sizeof(double) * nz);
                return BN_STEP_OK;
            }
        }
    }
    if (nt) {
        const double *trk = res + nz + no + 9 * L->nc;
        s->n_pieces = 1;
        s->piece_tau[0] = h;
        memcpy(s->piece_a[0], trk, sizeof(double) * 2 * nt);
        memcpy(s->piece_b[0], trk + 2 * nt, sizeof(double) * 2 * nt);
    }
    memcpy(vec, res, sizeof(double) * nz);
    memcpy(out, res + nz, sizeof(double) * no);
    return BN_STEP_OK;
}
