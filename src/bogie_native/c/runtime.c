/*
 * FMI 2.0 co-simulation interface of a native bogie unit.
 *
 * The same variables, state machine and refusals as the pythonfmu slaves
 * (bogie_fmu_base.unit_slave): calls out of order, fixed parameters set after
 * initialisation, non-finite inputs or steps and invalid parameters give
 * fmi2Error with a log message naming the variable or call; a step beyond the
 * model's bounds (bogie_core.limits) or with a non-finite result gives
 * fmi2Discard. The unit's physics is the generated file's (BN_UNIT).
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "assess.h"
#include "stepper.h"
#include "track.h"
#include "resource.h"
#include "me.h"

#define MAX_P 64
#define MAX_S 8
#define MAX_STR 1024
#define STATE_MAGIC 0x53464e42u /* "BNFS" */
#define STATE_VERSION 3u
/* Input extrapolation for hosts that pass no derivatives: bogie_core.extrapolation (ORDER, KEEP) */
#define EXTRAPOLATION_ORDER 1
#define EXTRAPOLATION_KEEP (EXTRAPOLATION_ORDER + 1)

enum { INSTANTIATED, INITIALIZATION, STEPPING, TERMINATED, ERROR_STATE, STEP_FAILED };
static const char *const MODE_NAMES[] = {"instantiated", "initialization", "stepping", "terminated", "error",
                                         "step failed"};

/* Everything an FMU state holds (plain data: it is copied and serialised as bytes). */
typedef struct {
    int mode, built, variant, region, has_v_last;
    double p[MAX_P];
    char s[MAX_S][MAX_STR];
    double in[BN_MAX_EXT];
    double out[BN_MAX_OUT];
    double vec[BN_MAX_VEC];
    double t, start_time, events, v_last, s_pos, track_now[3];
    double lp[BN_LP_N], h2m; /* WheelRail: the 20 Hz low-pass and the 2 m mean of its output */
    /* per port with der(...) ports: its last samples (t, x), oldest first, and whether a derivative of it
       was ever set (extrapolate_inputs) */
    double hist[BN_MAX_EXT][2 * EXTRAPOLATION_KEEP];
    int hist_n[BN_MAX_EXT];
    unsigned char given[BN_MAX_EXT];
    bn_window win;
} bn_state;

typedef struct {
    bn_state st;
    const bn_unit_def *u;
    bn_stepper stepper;
    bn_track track;
    bn_lp_maps lp_maps;
    double lambda_min;
    char track_loaded[MAX_STR];
    char resources[MAX_STR]; /* the folder of fmuResourceLocation ("" if none: bn_resource_dir) */
    /* the parameters the stepper's matrices were built from (see restored) */
    int built_ok;
    double built_p[MAX_P];
    char built_s[MAX_S][MAX_STR];
    fmi2CallbackFunctions cb;
    char name[256];
    int logging;
    /* derivative ports (derivative_maps): of port i, the ports der(x), der(x,2) (-1: none); of a der port,
       its x; of output k, the outputs der(x), der(x,2) */
    int der_in[BN_MAX_EXT][2], base_in[BN_MAX_EXT], der_out[BN_MAX_OUT][2];
    int p_at_end; /* the index in p[] of inputs_at_step_end (-1: none) */
    void *next_live; /* the list of live instances (fmi2FreeInstance twice is a no-op) */
    /* inputs set to new values since the outputs were computed: their direct dependants are recomputed when
       read (feed_through) */
    unsigned char changed[BN_MAX_EXT];
    int any_changed;
    /* of each row of the port shift generator port_D, its non-zero columns in increasing order (shift) */
    unsigned char d_n[BN_MAX_EXT], d_col[BN_MAX_EXT][BN_MAX_EXT];
} inst;

/* ---- live instances: fmi2FreeInstance on a pointer that is not live (freed already) does nothing. The
   instance itself cannot carry the marker: it is large enough to be unmapped when freed. ---- */
static inst *live_head;
#if defined(_MSC_VER)
#include <intrin.h>
static volatile long live_lock;
#define LIVE_LOCK() while (_InterlockedExchange(&live_lock, 1)) {}
#define LIVE_UNLOCK() _InterlockedExchange(&live_lock, 0)
#else
static volatile char live_lock;
#define LIVE_LOCK() while (__atomic_test_and_set(&live_lock, __ATOMIC_ACQUIRE)) {}
#define LIVE_UNLOCK() __atomic_clear(&live_lock, __ATOMIC_RELEASE)
#endif

static void live_add(inst *c)
{
    LIVE_LOCK();
    c->next_live = live_head;
    live_head = c;
    LIVE_UNLOCK();
}

/* 1 if c was live (now removed from the list), 0 if not */
static int live_remove(const void *c)
{
    int found = 0;
    LIVE_LOCK();
    for (inst **p = &live_head; *p; p = (inst **)&(*p)->next_live)
        if (*p == c) {
            *p = (*p)->next_live;
            found = 1;
            break;
        }
    LIVE_UNLOCK();
    return found;
}

static void feed_through(inst *c);

static void clear_changed(inst *c)
{
    memset(c->changed, 0, sizeof c->changed);
    c->any_changed = 0;
}

typedef struct {
    uint32_t magic, version;
    char guid[64];
    uint64_t length, checksum;
} state_header;

static void logf_(inst *c, fmi2Status status, const char *fmt, ...)
{
    char msg[2048];
    va_list args;
    va_start(args, fmt);
    vsnprintf(msg, sizeof msg, fmt, args);
    va_end(args);
    if (c->cb.logger) {
        /* the message is passed as an argument: a '%' in it is not a format directive */
        c->cb.logger(c->cb.componentEnvironment, c->name, status, status == fmi2Error ? "logStatusError" :
                     status == fmi2Discard ? "logStatusDiscard" : "logAll", "%s", msg);
    }
}

/* Log "function: message" with fmi2Error. */
static fmi2Status log_refusal(inst *c, const char *function, const char *fmt, va_list args)
{
    char msg[1800];
    vsnprintf(msg, sizeof msg, fmt, args);
    logf_(c, fmi2Error, "%s: %s", function, msg);
    return fmi2Error;
}

static fmi2Status refuse(inst *c, const char *function, const char *fmt, ...)
{
    va_list args;
    va_start(args, fmt);
    c->st.mode = ERROR_STATE;
    log_refusal(c, function, fmt, args);
    va_end(args);
    return fmi2Error;
}

static const bn_var *var_search(const bn_unit_def *u, fmi2ValueReference vr)
{
    for (int k = 0; k < u->n_vars; k++)
        if (u->vars[k].vr == vr) return &u->vars[k];
    return NULL;
}

/* inline: every get and set of every step looks up each of its references */
static inline const bn_var *var_of(const inst *c, fmi2ValueReference vr)
{
    const bn_unit_def *u = c->u;
    if (vr < (fmi2ValueReference)u->n_vars && u->vars[vr].vr == vr) return &u->vars[vr];
    return var_search(u, vr);
}

static const char *const *strings(const inst *c, const char **buf)
{
    for (int k = 0; k < c->u->n_s && k < MAX_S; k++) buf[k] = c->st.s[k];
    return buf;
}

static void reset_values(inst *c)
{
    const bn_unit_def *u = c->u;
    memset(&c->st, 0, sizeof c->st);
    memcpy(c->st.p, u->p_start, sizeof(double) * u->n_p);
    for (int k = 0; k < u->n_s; k++) snprintf(c->st.s[k], MAX_STR, "%s", u->s_start[k]);
    memcpy(c->st.in, u->in_start, sizeof(double) * u->n_ports);
    c->st.mode = INSTANTIATED;
}

static double speed(const inst *c)
{
    return c->u->v_port >= 0 ? c->st.in[c->u->v_port] : 1.0;
}

static void set_ports(inst *c)
{
    double *ext = c->st.vec + 2 * c->stepper.lay->n;
    memcpy(ext, c->st.in, sizeof(double) * c->u->n_ports);
    ext[c->stepper.lay->n_ext - 1] = 1.0;
}

/* Select the variant, load the track, set the initial state (the slave's build_unit). */
static int build(inst *c, const char *function)
{
    const bn_unit_def *u = c->u;
    const char *sbuf[MAX_S];
    char msg[1024] = "";
    c->built_ok = 0;
    int variant = u->select(c->st.p, strings(c, sbuf), msg, sizeof msg);
    if (variant < 0) {
        refuse(c, function, "%s", msg);
        return -1;
    }
    if (u->track && u->s_track_file >= 0) {
        const char *file = c->st.s[u->s_track_file];
        if (strcmp(file, c->track_loaded) != 0 || (file[0] && !c->track.n)) {
            bn_track_free(&c->track);
            c->track_loaded[0] = '\0';
            char path[2 * MAX_STR];
            if (bn_resource_path(c->resources, "track_file", file, path, sizeof path, msg, sizeof msg)) {
                refuse(c, function, "%s", msg);
                return -1;
            }
            if (file[0]) {
                if (bn_track_load(&c->track, path, u->uniform_rtol, u->run_in, msg, sizeof msg)) {
                    refuse(c, function, "%s", msg);
                    return -1;
                }
                snprintf(c->track_loaded, MAX_STR, "%s", file);
            }
        }
    }
    if (u->substeps) { /* WheelsetUnit's checks of its sub-step parameters */
        double spw = c->st.p[u->p_spw], dmax = c->st.p[u->p_step_max];
        if (!(spw >= 1.0)) {
            refuse(c, function, "samples_per_wavelength = %.17g: expected an integer >= 1", spw);
            return -1;
        }
        if (!(dmax > 0.0 && isfinite(dmax))) {
            refuse(c, function, "sample_step_max_s = %.17g: expected a sub-step > 0 s", dmax);
            return -1;
        }
    }
    c->lambda_min = bn_track_shortest_wavelength(&c->track);
    bn_stepper_clear(&c->stepper); /* the step matrices belong to the parameters */
    c->st.variant = variant;
    c->stepper.variant = variant;
    c->stepper.lay = &u->layouts[variant];
    c->stepper.p = c->st.p;
    c->stepper.has_v_last = 0;
    bn_stepper_law(&c->stepper);
    memset(c->st.vec, 0, sizeof c->st.vec);
    u->initial(variant, c->st.p, c->st.vec);
    set_ports(c);
    c->st.region = bn_region_now(&c->stepper, c->st.vec);
    c->st.t = 0.0;
    c->st.events = 0.0;
    c->st.has_v_last = 0;
    c->st.s_pos = u->p_x >= 0 && u->track ? c->st.p[u->p_x] : 0.0;
    bn_track_derivatives(&c->track, c->st.s_pos, c->st.track_now);
    c->st.built = 1;
    memcpy(c->built_p, c->st.p, sizeof c->built_p);
    memcpy(c->built_s, c->st.s, sizeof c->built_s);
    c->built_ok = 1;
    return 0;
}

static int check_speed(inst *c, const char *function, double v)
{
    if (c->u->v_port >= 0 && !(v >= c->u->v_min && isfinite(v))) {
        refuse(c, function, "v = %.17g: expected a speed >= %g m/s (linear creep is meaningless below)", v,
               c->u->v_min);
        return -1;
    }
    return 0;
}

/* All outputs from the linear ones (out[0..n_lin)) and the tracked extremes (units._Unit._compose). */
static void compose(inst *c, double *out, const double *lo, const double *hi, double h2_lo, double h2_hi)
{
    const bn_unit_def *u = c->u;
    for (int k = 0; k < u->n_trk; k++) {
        out[u->out_trk[2 * k]] = hi[k];
        out[u->out_trk[2 * k + 1]] = lo[k];
    }
    if (u->out_hlp >= 0) {
        out[u->out_hlp] = c->st.lp[0];
        out[u->out_h2m] = c->st.h2m;
        out[u->out_h2m_max] = h2_hi;
        out[u->out_h2m_min] = h2_lo;
    }
}

/* The rail inputs of vec: the exact track, slope and curvature at the current s (WheelsetUnit._track_exact). */
static void track_exact(inst *c, double *vec, double v)
{
    if (!c->u->track) return;
    double *coef = vec + 2 * c->stepper.lay->n + c->u->n_ports;
    coef[0] = c->st.track_now[0];
    coef[1] = v * c->st.track_now[1];
    coef[2] = v * v * c->st.track_now[2];
    coef[3] = 0.0;
}

/* Outputs at the initial time for the current inputs (the slave's _refresh). */
static int refresh(inst *c, const char *function)
{
    if (build(c, function)) return -1;
    double v = speed(c);
    if (check_speed(c, function, v)) return -1;
    set_ports(c);
    track_exact(c, c->st.vec, v);
    c->st.region = bn_region_now(&c->stepper, c->st.vec);
    bn_outputs_now(&c->stepper, c->st.vec, c->st.region, v, c->st.out);
    clear_changed(c);
    double now[BN_MAX_TRK];
    for (int k = 0; k < c->u->n_trk; k++) now[k] = c->st.out[c->u->trk[k]];
    double H0 = c->u->n_trk ? now[0] : 0.0;
    memset(c->st.lp, 0, sizeof c->st.lp);
    memset(&c->st.win, 0, sizeof c->st.win);
    c->st.lp[0] = H0; /* the low-pass's steady state */
    c->st.h2m = H0;
    compose(c, c->st.out, now, now, H0, H0);
    return 0;
}

/* Why the outputs show a state beyond bogie_core.limits, or NULL. */
static const char *violation(inst *c, const double *out, char *buf, size_t len)
{
    const bn_unit_def *u = c->u;
    double y = out[u->out_y], psi = out[u->out_psi];
    if (!(-u->y_max <= y && y <= u->y_max)) {
        snprintf(buf, len, "|y| = %.4g m exceeds the bound %g m", fabs(y), u->y_max);
        return buf;
    }
    if (!(-u->psi_max <= psi && psi <= u->psi_max)) {
        snprintf(buf, len, "|psi| = %.4g rad exceeds the bound %g rad", fabs(psi), u->psi_max);
        return buf;
    }
    if (u->out_y_track >= 0) {
        double y_r = y - out[u->out_y_track], limit = c->stepper.law[2] + u->flange_height;
        if (!(-limit <= y_r && y_r <= limit)) {
            snprintf(buf, len, "wheelset derailed: |y - y_track| = %.4g mm exceeds flange clearance + flange height "
                     "= %.4g mm", fabs(y_r) * 1e3, limit * 1e3);
            return buf;
        }
    }
    return NULL;
}

/* ---- input and output derivatives ------------------------------------------------------------------------
 * The ports der(x), der(x,2) carry the derivatives of a kinematic x (der(F) of a force). The standard calls
 * fmi2SetRealInputDerivatives / fmi2GetRealOutputDerivatives are a second route to the same ports; where a
 * step comes with neither for an input, the input's derivatives are extrapolated from its samples. */

/* The variable named ``name`` of kind ``kind`` ('i', 'o'), or NULL. */
static const bn_var *var_named(const inst *c, const char *name, char kind)
{
    for (int k = 0; k < c->u->n_vars; k++)
        if (c->u->vars[k].kind == kind && strcmp(c->u->vars[k].name, name) == 0) return &c->u->vars[k];
    return NULL;
}

/* der_in, base_in, der_out from the variable names (FMI structured names der(x), der(x,2)). */
static void derivative_maps(inst *c)
{
    char name[300];
    for (int i = 0; i < BN_MAX_EXT; i++) c->der_in[i][0] = c->der_in[i][1] = c->base_in[i] = -1;
    for (int i = 0; i < BN_MAX_OUT; i++) c->der_out[i][0] = c->der_out[i][1] = -1;
    for (int k = 0; k < c->u->n_vars; k++) {
        const bn_var *v = &c->u->vars[k];
        if (v->type != 'R' || (v->kind != 'i' && v->kind != 'o') || strncmp(v->name, "der(", 4) == 0) continue;
        for (int order = 1; order <= 2; order++) {
            if (order == 1) snprintf(name, sizeof name, "der(%s)", v->name);
            else snprintf(name, sizeof name, "der(%s,%d)", v->name, order);
            const bn_var *d = var_named(c, name, v->kind);
            if (!d) continue;
            if (v->kind == 'o') {
                c->der_out[v->index][order - 1] = d->index;
            } else {
                c->der_in[v->index][order - 1] = d->index;
                c->base_in[d->index] = v->index;
            }
        }
    }
}

/* Before a step from t by dt: record each chained input's sample (t, x); where no derivative of it was ever set
 * (either route, any mode), its der ports take the derivatives at t of the polynomial through its last samples
 * (bogie_core.extrapolation.derivatives, inlined: divided differences, exactly zero for equal samples).
 * With inputs_at_step_end = 1 the sample is the value at t + dt, and such an input starts the step from its
 * previous sample along the line to it (bogie_core.extrapolation.from_step_end, inlined); set[i] then keeps the
 * value set, which the caller puts back once the step has read its ports (returns 1, else 0). */
static int extrapolate_inputs(inst *c, double t, double dt, double *set)
{
    int at_end = c->p_at_end >= 0 && c->st.p[c->p_at_end] == 1.0, moved = 0;
    for (int i = 0; i < c->u->n_ports; i++) {
        if (c->der_in[i][0] < 0 && c->der_in[i][1] < 0) continue;
        double *h = c->st.hist[i];
        int n = c->st.hist_n[i];
        if (at_end) {
            if (c->st.given[i]) continue;
            double x = c->st.in[i], previous = n ? h[1] : x; /* the first step: held */
            h[0] = t + dt;
            h[1] = x;
            c->st.hist_n[i] = 1;
            set[i] = x;
            c->st.in[i] = previous;
            if (c->der_in[i][0] >= 0) c->st.in[c->der_in[i][0]] = (x - previous) / dt;
            if (c->der_in[i][1] >= 0) c->st.in[c->der_in[i][1]] = 0.0;
            moved = 1;
            continue;
        }
        if (n && h[2 * (n - 1)] == t) n--; /* the same communication point again: the newer value replaces it */
        if (n == EXTRAPOLATION_KEEP) {
            memmove(h, h + 2, sizeof(double) * 2 * (n - 1));
            n--;
        }
        h[2 * n] = t;
        h[2 * n + 1] = c->st.in[i];
        c->st.hist_n[i] = ++n;
        if (c->st.given[i]) continue;
        int m = n < EXTRAPOLATION_ORDER + 1 ? n : EXTRAPOLATION_ORDER + 1;
        double d1 = 0.0, d2 = 0.0;
        if (m >= 2) {
            double t0 = h[2 * (n - 1)], u0 = h[2 * (n - 1) + 1], t1 = h[2 * (n - 2)], u1 = h[2 * (n - 2) + 1];
            double f01 = (u0 - u1) / (t0 - t1);
            d1 = f01;
            if (m >= 3) {
                double t2 = h[2 * (n - 3)], u2 = h[2 * (n - 3) + 1];
                double f012 = (f01 - (u1 - u2) / (t1 - t2)) / (t0 - t2);
                d1 = f01 + f012 * (t0 - t1);
                d2 = 2.0 * f012;
            }
        }
        if (c->der_in[i][0] >= 0) c->st.in[c->der_in[i][0]] = d1;
        if (c->der_in[i][1] >= 0) c->st.in[c->der_in[i][1]] = d2;
    }
    return moved;
}

/* ---- sub-steps: the ports re-expanded about each sub-step start ------------------------------------------ */
static void shift_columns(inst *c)
{
    int n = c->u->n_ports;
    for (int i = 0; c->u->substeps && i < n; i++) {
        c->d_n[i] = 0;
        for (int j = 0; j < n; j++)
            if (c->u->port_D[i * n + j] != 0.0) c->d_col[i][c->d_n[i]++] = (unsigned char)j;
    }
}

/* y = port_D x, each row summed from 0.0 left to right. With x finite a zero entry's term is a signed
   zero, which leaves such a sum's bits as they are (it is never -0.0): only the non-zero columns are
   summed. */
static void shift(const inst *c, const double *x, double *y)
{
    int n = c->u->n_ports, finite = 1;
    const double *D = c->u->port_D;
#ifndef BN_REFERENCE_ARITHMETIC
    for (int j = 0; j < n; j++) finite &= isfinite(x[j]) != 0;
#else
    finite = 0; /* every column summed */
#endif
    for (int i = 0; i < n; i++) {
        double acc = 0.0;
        if (finite)
            for (int k = 0; k < c->d_n[i]; k++) acc += D[i * n + c->d_col[i][k]] * x[c->d_col[i][k]];
        else
            for (int j = 0; j < n; j++) acc += D[i * n + j] * x[j];
        y[i] = acc;
    }
}

/* ---- life cycle -------------------------------------------------------------------------------------- */
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean logging)
{
    (void)visible;
    if (!functions || (type != fmi2CoSimulation && type != fmi2ModelExchange) || !guid || strcmp(guid, BN_UNIT.guid) != 0) {
        if (functions && functions->logger)
            functions->logger(functions->componentEnvironment, name ? name : "?", fmi2Error, "logStatusError",
                              "fmi2Instantiate: %s", type != fmi2CoSimulation && type != fmi2ModelExchange
                              ? "unknown interface type"
                              : "GUID does not match this FMU's modelDescription.xml");
        return NULL;
    }
    const bn_unit_def *u = &BN_UNIT;
    if (u->n_p > MAX_P || u->n_s > MAX_S || u->n_out > BN_MAX_OUT || u->n_ports > BN_MAX_EXT || u->n_trk > BN_MAX_TRK)
        return NULL;
    for (int k = 0; k < u->n_variants; k++) {
        const bn_layout *L = &u->layouts[k];
        if (2 * L->n > BN_MAX_NZ || L->n_in > BN_MAX_IN || L->n_ext > BN_MAX_EXT || L->nc > 1) return NULL;
    }
    inst *c = calloc(1, sizeof(inst));
    if (!c) return NULL;
    c->u = u;
    c->cb = *functions;
    c->logging = logging;
    snprintf(c->name, sizeof c->name, "%s", name ? name : "");
    bn_resource_dir(resources, c->resources, sizeof c->resources);
    c->stepper.def = u;
    derivative_maps(c);
    shift_columns(c);
    const bn_var *at_end = var_named(c, "inputs_at_step_end", 'p');
    c->p_at_end = at_end && at_end->type == 'I' ? at_end->index : -1;
    reset_values(c);
    live_add(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    inst *c = comp;
    if (!c || !live_remove(c)) return; /* NULL, or freed already */
    bn_track_free(&c->track);
    free(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    (void)n;
    (void)cats;
    if (!c) return fmi2Error;
    ((inst *)c)->logging = on;
    return fmi2OK;
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stop_defined, fmi2Real stop)
{
    inst *c = comp;
    (void)tol_defined;
    (void)tol;
    (void)stop_defined;
    (void)stop;
    if (!c) return fmi2Error;
    if (c->st.mode != INSTANTIATED)
        return refuse(c, "fmi2SetupExperiment", "called in the %s state", MODE_NAMES[c->st.mode]);
    if (!isfinite(start)) return refuse(c, "fmi2SetupExperiment", "start time %g must be finite", start);
    c->st.start_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (c->st.mode != INSTANTIATED)
        return refuse(c, "fmi2EnterInitializationMode", "called in the %s state", MODE_NAMES[c->st.mode]);
    c->st.mode = INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    inst *c = comp;
    char buf[256];
    if (!c) return fmi2Error;
    if (c->st.mode != INITIALIZATION)
        return refuse(c, "fmi2ExitInitializationMode", "called in the %s state", MODE_NAMES[c->st.mode]);
    if (c->p_at_end >= 0 && c->st.p[c->p_at_end] != 0.0 && c->st.p[c->p_at_end] != 1.0)
        return refuse(c, "fmi2ExitInitializationMode", "inputs_at_step_end = %.17g: expected 0 or 1",
                      c->st.p[c->p_at_end]);
    if (refresh(c, "fmi2ExitInitializationMode")) return fmi2Error;
    const char *why = violation(c, c->st.out, buf, sizeof buf);
    if (why) return refuse(c, "fmi2ExitInitializationMode", "initial state out of bounds: %s", why);
    memset(c->st.hist_n, 0, sizeof c->st.hist_n);
    c->st.mode = STEPPING;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (c->st.mode != STEPPING && c->st.mode != STEP_FAILED)
        return refuse(c, "fmi2Terminate", "called in the %s state", MODE_NAMES[c->st.mode]);
    c->st.mode = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    inst *c = comp;
    if (!c) return fmi2Error;
    reset_values(c);
    bn_stepper_clear(&c->stepper);
    clear_changed(c);
    return fmi2OK;
}

/* ---- values --------------------------------------------------------------------------------------------- */
static int readable(inst *c, const bn_var *v)
{
    return v->kind != 'o' || (c->st.mode != INSTANTIATED);
}

static fmi2Status check_get(inst *c, const char *function, const fmi2ValueReference vr[], size_t n, char type,
                            const void *value)
{
    if (!c) return fmi2Error;
    if (n && !vr) return refuse(c, function, "null value reference array");
    if (n && !value) return refuse(c, function, "null value array");
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        if (!v && type == 'R' && bn_me_is_variable(c, vr[k])) continue; /* a state or derivative (me.c) */
        if (!v || v->type != type) return refuse(c, function, "value reference %u is not a%s variable", vr[k],
                                                 type == 'R' ? " Real" : type == 'I' ? "n Integer" : " String");
        if (!readable(c, v)) return refuse(c, function, "output %s read in the %s state", v->name,
                                           MODE_NAMES[c->st.mode]);
    }
    if (c->st.mode == INITIALIZATION && refresh(c, function)) return fmi2Error;
    return fmi2OK;
}

/* The value of Real variable v (not a state or derivative of me.c). */
static double real_value(const inst *c, const bn_var *v)
{
    return v->kind == 'p' ? c->st.p[v->index] : v->kind == 'i' ? c->st.in[v->index] : c->st.out[v->index];
}

/* fmi2GetReal between steps where every reference is a Real variable: check_get's checks all hold there
   (every variable is readable, no refresh), so the values are read in one pass (1), else 0 (nothing read). */
static int get_stepping(inst *c, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    if (c->st.mode != STEPPING || (n && (!vr || !value))) return 0;
    if (c->any_changed) {
        for (size_t k = 0; k < n; k++) {
            const bn_var *v = var_of(c, vr[k]);
            if (!v || v->type != 'R') return 0;
        }
        feed_through(c);
    }
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        if (!v || v->type != 'R') return 0;
        value[k] = real_value(c, v);
    }
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Real value[])
{
    inst *c = comp;
    if (c && get_stepping(c, vr, n, value)) return fmi2OK;
    fmi2Status s = check_get(c, "fmi2GetReal", vr, n, 'R', value);
    if (s != fmi2OK) {
        for (size_t k = 0; value && k < n; k++) value[k] = NAN;
        return s;
    }
    if (c->any_changed) feed_through(c);
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        if (!v) {
            if (bn_me_real(c, vr[k], &value[k])) return fmi2Error;
            continue;
        }
        value[k] = real_value(c, v);
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Integer value[])
{
    inst *c = comp;
    fmi2Status s = check_get(c, "fmi2GetInteger", vr, n, 'I', value);
    if (s != fmi2OK) return s;
    for (size_t k = 0; k < n; k++) value[k] = (fmi2Integer)c->st.p[var_of(c, vr[k])->index];
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[])
{
    return n ? check_get(comp, "fmi2GetBoolean", vr, n, 'B', value) : (comp ? fmi2OK : fmi2Error);
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, fmi2String value[])
{
    inst *c = comp;
    fmi2Status s = check_get(c, "fmi2GetString", vr, n, 'S', value);
    if (s != fmi2OK) return s;
    for (size_t k = 0; k < n; k++) value[k] = c->st.s[var_of(c, vr[k])->index];
    return fmi2OK;
}

static fmi2Status check_set(inst *c, const char *function, const bn_var *v, fmi2ValueReference vr, char type)
{
    if (!v || v->type != type)
        return refuse(c, function, "value reference %u is not a%s variable", vr,
                      type == 'R' ? " Real" : type == 'I' ? "n Integer" : type == 'S' ? " String" : " Boolean");
    if (v->kind == 'o') return refuse(c, function, "%s is an output and cannot be set", v->name);
    if (c->st.mode != INSTANTIATED && c->st.mode != INITIALIZATION && c->st.mode != STEPPING)
        return refuse(c, function, "cannot set %s in the %s state", v->name, MODE_NAMES[c->st.mode]);
    if (v->kind == 'p' && c->st.mode == STEPPING)
        return refuse(c, function, "%s is a fixed parameter and cannot be set after initialisation", v->name);
    return fmi2OK;
}

/* Between steps: the outputs that the inputs marked in c->changed reach directly, at the current state and
   inputs (units._Unit.outputs_at); the state and the other outputs stay. A speed below the minimum is left
   to fmi2DoStep to refuse. (Initialisation mode recomputes every output when read: refresh.) */
static void feed_through(inst *c)
{
    const bn_unit_def *u = c->u;
    const unsigned char *changed = c->changed;
    double vec[BN_MAX_VEC], lin[BN_MAX_OUT], v = speed(c);
    if (c->st.mode != STEPPING || (u->v_port >= 0 && !(v >= u->v_min && isfinite(v)))) return;
    memcpy(vec, c->st.vec, sizeof vec);
    memcpy(vec + 2 * c->stepper.lay->n, c->st.in, sizeof(double) * u->n_ports);
    track_exact(c, vec, v);
    bn_outputs_now(&c->stepper, vec, bn_region_now(&c->stepper, vec), v, lin);
    for (int k = 0; k < u->n_lin; k++)
        for (int j = 0; j < u->n_ports; j++)
            if (changed[j] && u->reaches[j * u->n_out + k]) {
                c->st.out[k] = lin[k];
                break;
            }
    clear_changed(c);
}

/* Input port ``port`` takes the value x (marked changed if it changes; a der port marks its input's derivative
   given). */
static void set_port(inst *c, int port, double x)
{
    if (c->st.in[port] != x) c->any_changed = c->changed[port] = 1;
    c->st.in[port] = x;
    if (c->base_in[port] >= 0) c->st.given[c->base_in[port]] = 1;
}

static void set_input(inst *c, const bn_var *v, double x) { set_port(c, v->index, x); }

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Real value[])
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (n && (!vr || !value)) return refuse(c, "fmi2SetReal", "null array");
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        if (v && v->type == 'R' && v->kind == 'i' && c->st.mode == STEPPING && isfinite(value[k])) {
            set_input(c, v, value[k]); /* the common case, which the checks below let through */
            continue;
        }
        if (check_set(c, "fmi2SetReal", v, vr[k], 'R') != fmi2OK) return fmi2Error;
        if (!isfinite(value[k]))
            return refuse(c, "fmi2SetReal", v->kind == 'i' ? "input %s = %g: must be finite" : "%s = %g: must be finite",
                          v->name, value[k]);
        if (v->kind == 'p') c->st.p[v->index] = value[k];
        else set_input(c, v, value[k]);
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[])
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (n && (!vr || !value)) return refuse(c, "fmi2SetInteger", "null array");
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        if (check_set(c, "fmi2SetInteger", v, vr[k], 'I') != fmi2OK) return fmi2Error;
        c->st.p[v->index] = (double)value[k];
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[])
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (n && (!vr || !value)) return refuse(c, "fmi2SetBoolean", "null array");
    for (size_t k = 0; k < n; k++)
        if (check_set(c, "fmi2SetBoolean", var_of(c, vr[k]), vr[k], 'B') != fmi2OK) return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n, const fmi2String value[])
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (n && (!vr || !value)) return refuse(c, "fmi2SetString", "null array");
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        if (check_set(c, "fmi2SetString", v, vr[k], 'S') != fmi2OK) return fmi2Error;
        if (!value[k] || strlen(value[k]) >= MAX_STR)
            return refuse(c, "fmi2SetString", "%s: expected a string shorter than %d bytes", v->name, MAX_STR);
        snprintf(c->st.s[v->index], MAX_STR, "%s", value[k]);
    }
    return fmi2OK;
}

/* ---- stepping -------------------------------------------------------------------------------------------------- */
fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean no_prior)
{
    inst *c = comp;
    char buf[512];
    double out[BN_MAX_OUT];
    int events = 0;
    (void)no_prior;
    if (!c) return fmi2Error;
    if (c->st.mode != STEPPING) return refuse(c, "fmi2DoStep", "called in the %s state", MODE_NAMES[c->st.mode]);
    if (!(h > 0.0 && isfinite(h)))
        return refuse(c, "fmi2DoStep", "communication step size %g must be positive and finite", h);
    if (!isfinite(t)) return refuse(c, "fmi2DoStep", "communication point %g must be finite", t);
    double v = speed(c);
    if (check_speed(c, "fmi2DoStep", v)) return fmi2Error;
    const bn_unit_def *u = c->u;
    int n_ports = u->n_ports, irregular = u->track && c->track.n, nt = u->n_trk, rc = BN_STEP_OK;
    int m = u->substeps ? bn_substeps(c->lambda_min, c->st.p[u->p_spw], c->st.p[u->p_step_max], v, h) : 1;
    if (m < 0) return refuse(c, "fmi2DoStep", "communication step size %g needs too many sub-steps", h);
    double hs = h / m, ports[BN_MAX_EXT], d1[BN_MAX_EXT], d2[BN_MAX_EXT], next[3];
    double lo[BN_MAX_TRK], hi[BN_MAX_TRK], plo[BN_MAX_TRK], phi[BN_MAX_TRK];
    double h2_lo = HUGE_VAL, h2_hi = -HUGE_VAL, I0 = c->st.lp[4];
    double *ext = c->st.vec + 2 * c->stepper.lay->n;
    int window_full = 0;
    for (int k = 0; k < nt; k++) {
        lo[k] = HUGE_VAL;
        hi[k] = -HUGE_VAL;
    }
    double set_values[BN_MAX_EXT];
    int moved = extrapolate_inputs(c, t, h, set_values);
    set_ports(c);
    memcpy(ports, c->st.in, sizeof(double) * n_ports);
    if (moved) /* the inputs keep the values set; the step starts from the earlier ones */
        for (int i = 0; i < n_ports; i++)
            if ((c->der_in[i][0] >= 0 || c->der_in[i][1] >= 0) && !c->st.given[i]) c->st.in[i] = set_values[i];
    if (m > 1) { /* the ports re-expanded about each sub-step start: x + tau (D x + tau/2 D^2 x) */
        shift(c, ports, d1);
        shift(c, d1, d2);
    }
    for (int j = 0; j < m && rc == BN_STEP_OK; j++) {
        int ev = 0;
        if (j) {
            double tau = j * hs;
            for (int i = 0; i < n_ports; i++) ext[i] = ports[i] + tau * (d1[i] + 0.5 * tau * d2[i]);
        }
        if (irregular) {
            bn_track_derivatives(&c->track, c->st.s_pos + v * hs, next);
            bn_track_hermite(c->st.track_now, next, v, hs, ext + n_ports);
        }
        c->stepper.v_last = c->st.v_last; /* every sub-step takes the path of a speed change since the last step */
        c->stepper.has_v_last = c->st.has_v_last;
        rc = bn_step(&c->stepper, c->st.vec, &c->st.region, v, hs, out, &ev);
        if (rc != BN_STEP_OK) break;
        events += ev;
        if (u->track) {
            c->st.s_pos += v * hs;
            if (irregular) memcpy(c->st.track_now, next, sizeof next);
        }
        if (!nt) continue;
        bn_extrema(&c->stepper, plo, phi);
        for (int k = 0; k < nt; k++) {
            if (plo[k] < lo[k]) lo[k] = plo[k];
            if (phi[k] > hi[k]) hi[k] = phi[k];
        }
        if (u->out_hlp < 0) continue;
        for (int q = 0; q < c->stepper.n_pieces; q++)
            if (bn_lowpass_advance(&c->lp_maps, u->lp_aug, c->st.lp, c->stepper.piece_tau[q], c->stepper.piece_a[q][0],
                                   c->stepper.piece_a[q][nt], c->stepper.piece_b[q][0], c->stepper.piece_b[q][nt]))
                rc = BN_STEP_FAILED;
        double I1 = c->st.lp[4];
        if (bn_window_push(&c->st.win, u->window, v * hs, v * (I1 - I0))) window_full = 1;
        I0 = I1;
        c->st.h2m = bn_window_mean(&c->st.win, u->window, c->st.lp[0]);
        if (bn_window_full(&c->st.win, u->window)) {
            if (c->st.h2m < h2_lo) h2_lo = c->st.h2m;
            if (c->st.h2m > h2_hi) h2_hi = c->st.h2m;
        }
        if (window_full) break;
    }
    if (window_full)
        return refuse(c, "fmi2DoStep", "communication step size %g: the %g m mean of H_lp would hold more than %d "
                      "intervals (use a longer step)", h, u->window, BN_WINDOW_CAP);
    if (h2_lo > h2_hi) h2_lo = h2_hi = c->st.h2m;
    if (rc == BN_STEP_OK) compose(c, out, lo, hi, h2_lo, h2_hi);
    for (int k = 0; rc == BN_STEP_OK && k < c->u->n_out; k++) /* e.g. H_lp at h ~ 1e-160: 1/(tau*tau) overflows */
        if (!isfinite(out[k])) rc = BN_STEP_FAILED;
    c->st.v_last = v;
    c->st.has_v_last = 1;
    const char *why = NULL;
    if (rc == BN_STEP_FAILED) why = "non-finite state or output";
    else if (rc == BN_STEP_TOO_MANY_EVENTS) {
        snprintf(buf, sizeof buf, "more than %d contact events in one step of %g s", c->u->max_events, h);
        why = buf;
    }
    if (!why) {
        c->st.events += events;
        c->st.t += h;
        why = violation(c, out, buf, sizeof buf);
    }
    if (why) {
        c->st.mode = STEP_FAILED;
        logf_(c, fmi2Discard, "fmi2DoStep: step from t = %.9g s by %.9g s discarded: %s", t, h, why);
        return fmi2Discard;
    }
    memcpy(c->st.out, out, sizeof(double) * c->u->n_out);
    clear_changed(c);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) { return c ? refuse(c, "fmi2CancelStep", "steps are synchronous") : fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    return c ? refuse(c, "fmi2GetStatus", "steps are synchronous: no status to report") : fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    inst *i = c;
    if (!c) return fmi2Error;
    if (s == fmi2LastSuccessfulTime && value) {
        *value = i->st.start_time + i->st.t;
        return fmi2OK;
    }
    return refuse(c, "fmi2GetRealStatus", "status kind %d not available", (int)s);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    return c ? refuse(c, "fmi2GetIntegerStatus", "not available") : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (!c) return fmi2Error;
    if (s != fmi2Terminated) return refuse(c, "fmi2GetBooleanStatus", "not available");
    if (!value) return refuse(c, "fmi2GetBooleanStatus", "null value pointer");
    *value = fmi2False; /* a discarded step asks for a shorter one, never to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    return c ? refuse(c, "fmi2GetStringStatus", "not available") : fmi2Error;
}

/* A refused derivative call: logged with fmi2Error, the instance's state unchanged (as the pythonfmu FMUs'). */
static fmi2Status refuse_call(inst *c, const char *function, const char *fmt, ...)
{
    va_list args;
    va_start(args, fmt);
    log_refusal(c, function, fmt, args);
    va_end(args);
    return fmi2Error;
}

/* An order-k derivative of input x sets der(x,k), as fmi2SetReal of that port does. A derivative beyond what
 * an input takes (order 2 of a force, any order of the speed v) is ignored with fmi2Warning. */
fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    inst *c = comp;
    const char *f = "fmi2SetRealInputDerivatives";
    if (!c) return fmi2Error;
    if (n && (!vr || !order || !value)) return refuse_call(c, f, "null array");
    if (c->st.mode != INSTANTIATED && c->st.mode != INITIALIZATION && c->st.mode != STEPPING)
        return refuse_call(c, f, "called in the %s state", MODE_NAMES[c->st.mode]);
    for (size_t k = 0; k < n; k++) { /* all checked before any is set */
        const bn_var *v = var_of(c, vr[k]);
        if (!v || v->type != 'R' || v->kind != 'i' || c->base_in[v->index] >= 0)
            return refuse_call(c, f, "value reference %u is not a Real input", vr[k]);
        if (order[k] < 1) return refuse_call(c, f, "%s: derivative order %d (expected >= 1)", v->name, (int)order[k]);
        if (!isfinite(value[k]))
            return refuse_call(c, f, "derivative of order %d of %s = %g: must be finite", (int)order[k], v->name,
                               value[k]);
    }
    int ignored = 0;
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        int port = order[k] <= 2 ? c->der_in[v->index][order[k] - 1] : -1;
        if (port < 0) {
            if (!ignored++)
                logf_(c, fmi2Warning, "%s: %s: derivative of order %d ignored (the unit takes this input's derivatives "
                      "up to order %d)", f, v->name, (int)order[k],
                      c->der_in[v->index][1] >= 0 ? 2 : c->der_in[v->index][0] >= 0 ? 1 : 0);
            continue;
        }
        set_port(c, port, value[k]); /* as fmi2SetReal of der(x, k): its feedthrough outputs follow */
    }
    return ignored ? fmi2Warning : fmi2OK;
}

/* An order-k derivative of output x is der(x,k) at the current time (after fmi2DoStep: the end of the step),
 * exact. Outputs without that port (order 2 of a force, the assessment outputs): fmi2Error. */
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[])
{
    inst *c = comp;
    const char *f = "fmi2GetRealOutputDerivatives";
    if (!c) return fmi2Error;
    if (n && (!vr || !order || !value)) return refuse_call(c, f, "null array");
    if (c->st.mode == INSTANTIATED) return refuse_call(c, f, "called in the %s state", MODE_NAMES[c->st.mode]);
    for (size_t k = 0; k < n; k++) {
        const bn_var *v = var_of(c, vr[k]);
        if (!v || v->type != 'R' || v->kind != 'o' || strncmp(v->name, "der(", 4) == 0)
            return refuse_call(c, f, "value reference %u is not a Real output", vr[k]);
        if (order[k] < 1 || order[k] > 2 || c->der_out[v->index][order[k] - 1] < 0)
            return refuse_call(c, f, "%s has no derivative of order %d (only outputs with der(...) ports have them, "
                               "up to the highest of those)", v->name, (int)order[k]);
    }
    if (c->st.mode == INITIALIZATION && refresh(c, f)) return fmi2Error;
    for (size_t k = 0; k < n; k++) value[k] = c->st.out[c->der_out[var_of(c, vr[k])->index][order[k] - 1]];
    return fmi2OK;
}

/* ---- directional derivatives: d outputs / d inputs at the current point ------------------------------------------- */
/* The linear outputs are OB [z; P ext] in the current contact region, with OB of the current speed: along a
 * direction of the ports other than the speed the derivative is that map applied to [0; P d], exact. Along
 * the speed (which the matrices depend on) it is a central difference of the same map (relative step 1e-6).
 * The in-step extremes, H_lp and H_2m are statistics of the last step (0), except in initialisation mode,
 * where they are the tracked outputs themselves. */
static void dd_linear(inst *c, const double *ports, double v, double *out)
{
    double vec[BN_MAX_VEC];
    memcpy(vec, c->st.vec, sizeof vec);
    memcpy(vec + 2 * c->stepper.lay->n, ports, sizeof(double) * c->u->n_ports);
    bn_outputs_now(&c->stepper, vec, c->st.region, v, out);
}

static void dd_outputs(inst *c, const double *dports, double *dout)
{
    const bn_unit_def *u = c->u;
    const bn_layout *L = c->stepper.lay;
    double vec[BN_MAX_VEC] = {0}, lin[BN_MAX_OUT] = {0};
    double v = speed(c), dv = u->v_port >= 0 ? dports[u->v_port] : 0.0;
    memcpy(vec + 2 * L->n, dports, sizeof(double) * u->n_ports);
    if (u->v_port >= 0) vec[2 * L->n + u->v_port] = 0.0;
    bn_outputs_now(&c->stepper, vec, c->st.region, v, dout); /* exact: linear in the other ports */
    if (dv != 0.0) {
        double hi[BN_MAX_OUT], lo[BN_MAX_OUT], ports[BN_MAX_EXT];
        double d = 1e-6 * (fabs(v) > 1.0 ? fabs(v) : 1.0);
        memcpy(ports, c->st.in, sizeof(double) * u->n_ports);
        ports[u->v_port] = v + d;
        dd_linear(c, ports, v + d, hi);
        ports[u->v_port] = v - d;
        dd_linear(c, ports, v - d, lo);
        for (int k = 0; k < u->n_lin; k++) dout[k] += dv * (hi[k] - lo[k]) / (2.0 * d);
    }
    memcpy(lin, dout, sizeof(double) * u->n_lin);
    int init = c->st.mode == INITIALIZATION;
    for (int k = u->n_lin; k < u->n_out; k++) dout[k] = 0.0;
    for (int k = 0; k < u->n_trk; k++) {
        dout[u->out_trk[2 * k]] = init ? lin[u->trk[k]] : 0.0;
        dout[u->out_trk[2 * k + 1]] = init ? lin[u->trk[k]] : 0.0;
    }
    if (u->out_hlp >= 0 && u->n_trk) {
        double h = init ? lin[u->trk[0]] : 0.0;
        dout[u->out_hlp] = dout[u->out_h2m] = dout[u->out_h2m_max] = dout[u->out_h2m_min] = h;
    }
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference z[], size_t nz,
                                        const fmi2ValueReference u[], size_t nu, const fmi2Real dv[], fmi2Real dz[])
{
    inst *c = comp;
    const char *f = "fmi2GetDirectionalDerivative";
    if (!c) return fmi2Error;
    if ((nz && (!z || !dz)) || (nu && (!u || !dv))) return refuse(c, f, "null array");
    if (c->st.mode != INITIALIZATION && c->st.mode != STEPPING)
        return refuse(c, f, "called in the %s state", MODE_NAMES[c->st.mode]);
    double dports[BN_MAX_EXT] = {0}, dout[BN_MAX_OUT];
    for (size_t k = 0; k < nu; k++) {
        const bn_var *v = var_of(c, u[k]);
        if (!v || v->kind != 'i' || v->type != 'R')
            return refuse(c, f, "value reference %u is not a Real input (the knowns are inputs)", u[k]);
        dports[v->index] += dv[k];
    }
    for (size_t k = 0; k < nz; k++) {
        const bn_var *v = var_of(c, z[k]);
        if (!v || v->kind != 'o' || v->type != 'R')
            return refuse(c, f, "value reference %u is not a Real output (the unknowns are outputs)", z[k]);
    }
    if (c->st.mode == INITIALIZATION && refresh(c, f)) return fmi2Error;
    dd_outputs(c, dports, dout);
    for (size_t k = 0; k < nz; k++) dz[k] = dout[var_of(c, z[k])->index];
    return fmi2OK;
}

/* ---- FMU state ------------------------------------------------------------------------------------------------------ */
/* After restoring a state: the derived data (variant tables, flange law, track spline) of its parameters. */
static fmi2Status restored(inst *c, const char *function)
{
    /* a state with the parameters the unit was built from keeps the cached step matrices
       (they depend on the parameters, the region, v and h only; a rebuilt matrix is the same bits),
       so the implicit coupling's save/restore per macro step is a copy, not a rebuild */
    if (c->st.built && c->built_ok && memcmp(c->built_p, c->st.p, sizeof c->built_p) == 0
        && memcmp(c->built_s, c->st.s, sizeof c->built_s) == 0)
        return fmi2OK;
    bn_stepper_clear(&c->stepper);
    if (!c->st.built) return fmi2OK;
    bn_state keep = c->st;
    if (build(c, function)) return fmi2Error;
    c->st = keep;
    return fmi2OK;
}

/* the bytes of the state a unit uses; the 2 m window (its last member, 128 KB) only for the
   units that filter H, so saving and restoring a drive or frame allocates and copies a few KB (the rest
   of its serialisation is zeros) */
static size_t state_bytes(const inst *c)
{
    return c->u->out_hlp >= 0 ? sizeof(bn_state) : offsetof(bn_state, win);
}

/* The first field of a state (restored or deserialised) out of range for this instance's layout, or NULL:
   every mode, flag, index and count must be one the unit can hold, or a step would index out of bounds. */
static const char *state_problem(const inst *c, const bn_state *s)
{
    if (s->mode < INSTANTIATED || s->mode > STEP_FAILED) return "mode";
    if ((s->built != 0 && s->built != 1) || (s->has_v_last != 0 && s->has_v_last != 1)) return "flags";
    if (s->variant < 0 || s->variant >= c->u->n_variants) return "variant";
    if (s->region < -1 || s->region > 1) return "region";
    if (!isfinite(s->t) || !isfinite(s->start_time)) return "time";
    if (c->u->out_hlp < 0) return NULL; /* no 2 m window in this unit's state (state_bytes) */
    if (s->win.head < 0 || s->win.head >= BN_WINDOW_CAP) return "window head";
    if (s->win.count < 0 || s->win.count > BN_WINDOW_CAP) return "window count";
    return NULL;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (!state) return refuse(c, "fmi2GetFMUstate", "null state pointer");
    if (c->st.mode == ERROR_STATE) return refuse(c, "fmi2GetFMUstate", "called in the error state");
    if (c->any_changed) feed_through(c); /* the state holds the outputs of its inputs */
    bn_state *s = *state ? (bn_state *)*state : malloc(state_bytes(c));
    if (!s) return refuse(c, "fmi2GetFMUstate", "out of memory");
    memcpy(s, &c->st, state_bytes(c));
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    inst *c = comp;
    if (!c) return fmi2Error;
    if (!state) return refuse(c, "fmi2SetFMUstate", "null state");
    const char *bad = state_problem(c, state);
    if (bad) return refuse(c, "fmi2SetFMUstate", "state field %s out of range for this FMU", bad);
    memcpy(&c->st, state, state_bytes(c));
    clear_changed(c);
    return restored(c, "fmi2SetFMUstate");
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    if (!comp) return fmi2Error;
    if (state) {
        free(*state);
        *state = NULL;
    }
    return fmi2OK;
}

static uint64_t checksum(const unsigned char *p, size_t n)
{
    uint64_t h = 1469598103934665603ull; /* FNV-1a */
    for (size_t k = 0; k < n; k++) h = (h ^ p[k]) * 1099511628211ull;
    return h;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    if (!comp) return fmi2Error;
    if (!state || !size) return refuse(comp, "fmi2SerializedFMUstateSize", "null %s", state ? "size pointer" : "state");
    *size = sizeof(state_header) + sizeof(bn_state);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte bytes[], size_t size)
{
    inst *c = comp;
    state_header h;
    if (!c) return fmi2Error;
    if (!state || !bytes || size < sizeof h + sizeof(bn_state))
        return refuse(c, "fmi2SerializeFMUstate", "buffer of %lu bytes, expected %lu", (unsigned long)size,
                      (unsigned long)(sizeof h + sizeof(bn_state)));
    memset(&h, 0, sizeof h);
    h.magic = STATE_MAGIC;
    h.version = STATE_VERSION;
    snprintf(h.guid, sizeof h.guid, "%s", c->u->guid);
    h.length = sizeof(bn_state);
    size_t used = state_bytes(c);
    memcpy(bytes + sizeof h, state, used);
    memset(bytes + sizeof h + used, 0, sizeof(bn_state) - used);
    h.checksum = checksum((const unsigned char *)bytes + sizeof h, sizeof(bn_state));
    memcpy(bytes, &h, sizeof h);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte bytes[], size_t size, fmi2FMUstate *state)
{
    inst *c = comp;
    state_header h;
    if (!c) return fmi2Error;
    if (!bytes || !state || size < sizeof h) return refuse(c, "fmi2DeSerializeFMUstate", "%lu bytes: too short",
                                                          (unsigned long)size);
    memcpy(&h, bytes, sizeof h);
    if (h.magic != STATE_MAGIC) return refuse(c, "fmi2DeSerializeFMUstate", "not a serialised state of this FMU");
    if (h.version != STATE_VERSION)
        return refuse(c, "fmi2DeSerializeFMUstate", "state format version %u, expected %u", h.version, STATE_VERSION);
    if (strncmp(h.guid, c->u->guid, sizeof h.guid) != 0)
        return refuse(c, "fmi2DeSerializeFMUstate", "state of another FMU (GUID %.40s)", h.guid);
    if (h.length != sizeof(bn_state) || size != sizeof h + sizeof(bn_state))
        return refuse(c, "fmi2DeSerializeFMUstate", "state of %lu bytes, expected %lu", (unsigned long)size,
                      (unsigned long)(sizeof h + sizeof(bn_state)));
    if (checksum((const unsigned char *)bytes + sizeof h, sizeof(bn_state)) != h.checksum)
        return refuse(c, "fmi2DeSerializeFMUstate", "checksum mismatch: the state bytes are corrupted");
    bn_state *s = malloc(sizeof(bn_state));
    if (!s) return refuse(c, "fmi2DeSerializeFMUstate", "out of memory");
    memcpy(s, bytes + sizeof h, sizeof(bn_state));
    const char *bad = state_problem(c, s);
    if (bad) {
        free(s);
        return refuse(c, "fmi2DeSerializeFMUstate", "state field %s out of range for this FMU", bad);
    }
    for (int k = 0; k < MAX_S; k++) s->s[k][MAX_STR - 1] = '\0';
    *state = s;
    return fmi2OK;
}

/* ---- internals for the Model Exchange interface (me.c, me.h) ------------------------------------------------------ */
bn_me_view bn_me_view_of(fmi2Component comp)
{
    inst *c = comp;
    bn_me_view w = {c->u, &c->stepper, &c->track, c->st.vec, c->st.in, c->st.out, &c->st.t, &c->st.start_time,
                    &c->st.s_pos, c->st.track_now, &c->st.events, &c->st.region};
    return w;
}

int bn_me_phase(fmi2Component comp)
{
    int mode = ((inst *)comp)->st.mode;
    return mode == INITIALIZATION ? 1 : mode == STEPPING ? 2 : 0;
}

int bn_me_refresh(fmi2Component comp, const char *function) { return refresh(comp, function); }

int bn_me_load_inputs(fmi2Component comp, const char *function)
{
    inst *c = comp;
    double v = speed(c);
    if (check_speed(c, function, v)) return -1;
    set_ports(c);
    if (c->u->track) bn_track_derivatives(&c->track, c->st.s_pos, c->st.track_now);
    track_exact(c, c->st.vec, v);
    return 0;
}

void bn_me_outputs(fmi2Component comp)
{
    inst *c = comp;
    double now[BN_MAX_TRK];
    bn_outputs_now(&c->stepper, c->st.vec, c->st.region, speed(c), c->st.out);
    for (int k = 0; k < c->u->n_trk; k++) now[k] = c->st.out[c->u->trk[k]];
    double H = c->u->n_trk ? now[0] : 0.0;
    c->st.lp[0] = H;
    c->st.h2m = H;
    compose(c, c->st.out, now, now, H, H);
    clear_changed(c);
}

const char *bn_me_violation(fmi2Component comp, char *buf, size_t len)
{
    inst *c = comp;
    return violation(c, c->st.out, buf, len);
}

fmi2Status bn_me_refuse(fmi2Component comp, const char *function, const char *fmt, ...)
{
    char msg[1800];
    va_list args;
    va_start(args, fmt);
    vsnprintf(msg, sizeof msg, fmt, args);
    va_end(args);
    return refuse(comp, function, "%s", msg);
}

void bn_me_log(fmi2Component comp, fmi2Status status, const char *fmt, ...)
{
    char msg[1800];
    va_list args;
    va_start(args, fmt);
    vsnprintf(msg, sizeof msg, fmt, args);
    va_end(args);
    logf_(comp, status, "%s", msg);
}

/* ---- for the other interfaces over this runtime (runtime.h) --------------------------------------------------- */
void *bn_live_environment(fmi2Component comp)
{
    void *env = NULL;
    LIVE_LOCK();
    for (inst *p = live_head; p; p = (inst *)p->next_live)
        if (p == comp) {
            env = p->cb.componentEnvironment;
            break;
        }
    LIVE_UNLOCK();
    return env;
}
