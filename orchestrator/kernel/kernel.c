/*
 * The master's compiled stepping loop: fixed-step Jacobi and Gauss-Seidel over the C functions of
 * FMI 2.0 and FMI 3.0 co-simulation FMUs, many macro steps per call.
 *
 * It does what orchestrator/algorithms.py and the fixed-step loop of orchestrator/execution.py do,
 * call for call and in the same arithmetic order, so that its results are bit-identical:
 *
 *   for each macro step n (t = t0 + n h):
 *     prev = signals                                     (the two halves of ``stacked``)
 *     Jacobi:       every slave: inputs = prev[src]; set; doStep;   then every slave: get
 *     Gauss-Seidel: every slave: inputs = W stacked; set; doStep; get
 *     every output finite, else stop
 *     rows[j] = signals                                  (the block the observers get)
 *
 * An FMI 2.0 slave whose adapter routes its chained inputs der(x, k) through fmi2SetRealInputDerivatives
 * (SlaveAdapter.standard_derivatives) gets the same values by that call, copied from its input buffer.
 * A slave's ports of other types than Float64 (but String) are set and got after the Float64 ones, one
 * typed call per type, converted as the Python loop converts them (set_typed, get_typed).
 *
 * Jacobi's gather copies the values (np.take). Gauss-Seidel's inputs are np.dot(W, stacked) in the
 * Python loop: a row of W that is one weight 1.0 (a plain connection) is the value plus 0.0, exactly
 * what the product gives; a slave with interpolated rows (derivative chains) calls the same BLAS
 * function numpy calls, so the sums are taken in the same order (the binding checks both against np.dot);
 * while every value is finite, the few terms of such rows are instead summed here in that function's
 * lanes and order (bc_summed), where the binding's check finds that they equal np.dot.
 * A failure stops the loop with the signals as the Python loop leaves them; ``bc_outcome`` says
 * what happened, and the binding (orchestrator/kernel/binding.py) turns it into the master's error.
 * No allocation, no global state; the caller owns every array.
 */
#include "kernel.h"

/* The inputs of slave ``s`` into its input buffer. */
void bc_gather(const bc_slave *s, const double *stacked, int64_t n_sig)
{
    if (s->gather == BC_COPY) {
        for (int64_t j = 0; j < s->n_gather; ++j) s->in_buf[j] = stacked[s->col[j]];
        return;
    }
    for (int64_t j = 0; j < s->n_gather; ++j)
        if (s->col[j] >= 0) s->in_buf[j] = stacked[s->col[j]] + 0.0;
    if (!s->n_dense) return;
    const double *x = stacked;
    int64_t m = 2 * n_sig;
    if (s->n_x) {
        for (int64_t k = 0; k < s->n_x; ++k) s->x[s->x_at[k]] = stacked[s->x_from[k]];
        x = s->x;
        m = s->m_x;
    }
    if (s->dgemv_int64)  /* what np.dot(W, stacked) calls, as it calls it */
        ((dgemv64)s->dgemv)(BC_COL_MAJOR, BC_TRANS, m, s->n_dense, 1.0, s->w, m, x, 1, 0.0, s->product, 1);
    else
        ((dgemv32)s->dgemv)(BC_COL_MAJOR, BC_TRANS, (int32_t)m, (int32_t)s->n_dense, 1.0, s->w, (int32_t)m, x, 1,
                            0.0, s->product, 1);
    for (int64_t j = 0; j < s->n_dense; ++j) s->in_buf[s->dense[j]] = s->product[j];
}

/*
 * The inputs of slave ``s`` from its rows' terms, as numpy's product W @ stacked gives them while
 * every value is finite (a zero weight then adds an exact zero): lane i mod 4 of column i
 * accumulates its terms in column order, by fused multiply-adds in a row of the BLAS kernel's groups
 * of four rows and by a product and a sum in a remainder row, and the lanes are added as
 * (0 + 2) + (1 + 3), then to 0.0 (the product's beta = 0). The binding offers this gather only
 * where it equals numpy's product on its checks (orchestrator/kernel/__init__.py).
 */
static void bc_summed(const bc_slave *s, const double *stacked)
{
    for (int64_t j = 0; j < s->n_gather; ++j)
        if (s->plain[j] >= 0) s->in_buf[j] = stacked[s->plain[j]] + 0.0;
    for (int64_t r = 0; r < s->n_rows; ++r) {
        double lane[8] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
        for (int64_t t = s->ptr[r]; t < s->ptr[r + 1]; ++t) {
            const int64_t l = s->t_lane[t];
            if (l < 4) lane[l] = fma(s->t_w[t], stacked[s->t_col[t]], lane[l]);
            else lane[l] = lane[l] + s->t_w[t] * stacked[s->t_col[t]];
        }
        const double *v = s->ptr[r] < s->ptr[r + 1] && s->t_lane[s->ptr[r]] >= 4 ? lane + 4 : lane;
        s->in_buf[s->row[r]] = ((v[0] + v[2]) + (v[1] + v[3])) + 0.0;
    }
}

/* The inputs of slave ``s``; ``finite``: every value in stacked is finite (BC_SUMMED may sum here). */
void bc_gather_inputs(const bc_slave *s, const double *stacked, int64_t n_sig, int64_t finite)
{
    if (s->gather == BC_SUMMED && finite) bc_summed(s, stacked);
    else bc_gather(s, stacked, n_sig);
}

int bc_all_finite(const double *v, int64_t n)
{
    for (int64_t k = 0; k < n; ++k)
        if (!isfinite(v[k])) return 0;
    return 1;
}

static int set_typed(const bc_slave *s);
static int get_typed(const bc_slave *s);

/* Whether the outputs slave ``s`` got are finite (Float64 and typed: only Float32 ones can be not). */
static int outputs_finite(const bc_slave *s)
{
    if (s->n_out && !bc_all_finite(s->out_buf, s->n_out)) return 0;
    for (int64_t g = 0; g < s->n_typed_out; ++g)
        if (s->typed_out[g].ctype == BC_F32 && !bc_all_finite(s->out_buf + s->typed_out[g].lo, s->typed_out[g].n))
            return 0;
    return 1;
}

int bc_set_inputs(const bc_slave *s)
{
    int st = 0;
    if (s->n_in) {
        if (s->fmi3) st = ((fmi3_rw)s->set_real)(s->component, s->in_vr, (size_t)s->n_in, s->in_buf, (size_t)s->n_in);
        else st = ((fmi2_rw)s->set_real)(s->component, s->in_vr, (size_t)s->n_in, s->in_buf);
        if (st > BC_WARNING) return st;
    }
    return s->n_typed_in ? set_typed(s) : st;
}

/* fmi2SetReal of the values and fmi2SetRealInputDerivatives of the derivatives (s->n_der > 0, FMI 2.0);
   ``function`` says which call returned the status. */
int bc_set_with_derivatives(const bc_slave *s, int64_t *function)
{
    int st = 0;
    *function = BC_SET;
    if (s->n_in) {
        for (int64_t j = 0; j < s->n_in; ++j) s->val_buf[j] = s->in_buf[s->val_at[j]];
        if ((st = ((fmi2_rw)s->set_real)(s->component, s->in_vr, (size_t)s->n_in, s->val_buf)) > BC_WARNING) return st;
    }
    for (int64_t j = 0; j < s->n_der; ++j) s->der_buf[j] = s->in_buf[s->der_at[j]];
    *function = BC_SET_DERIVATIVES;
    return ((fmi2_set_der)s->set_derivatives)(s->component, s->der_vr, (size_t)s->n_der, s->der_order, s->der_buf);
}

int bc_get_outputs(const bc_slave *s)
{
    int st = 0;
    if (s->n_out) {
        if (s->fmi3) st = ((fmi3_rw)s->get_real)(s->component, s->out_vr, (size_t)s->n_out, s->out_buf, (size_t)s->n_out);
        else st = ((fmi2_rw)s->get_real)(s->component, s->out_vr, (size_t)s->n_out, s->out_buf);
        if (st > BC_WARNING) return st;
    }
    return s->n_typed_out ? get_typed(s) : st;
}

/* doStep; on FMI 3.0 also a request to terminate or an early return (as Slave3Adapter.do_step). */
static int do_step(const bc_slave *s, double t, double h, bc_outcome *out)
{
    if (!s->fmi3) return ((fmi2_step)s->do_step)(s->component, t, h, 1);
    _Bool event = 0, terminate = 0, early = 0;
    double last = 0.0;
    int status = ((fmi3_step)s->do_step)(s->component, t, h, 0, &event, &terminate, &early, &last);
    if (status > BC_WARNING) return status;
    double end = t + h;
    if (terminate) { /* the binding records the request, and resumes the step after this slave */
        out->what = BC_TERMINATE;
        out->last = early ? last : end;
        out->status = early;
        return -1;
    }
    if (early && last < end - 1e-9 * fmax(1.0, fabs(end))) { out->what = BC_EARLY; out->last = last; return -1; }
    return status;
}

int bc_failed(bc_outcome *out, int64_t slave, int64_t function, int status)
{
    out->slave = slave;
    out->function = function;
    out->status = status;
    if (status >= 0) out->what = BC_STATUS;
    return 1;
}

/* One macro step from t by h; 0 if every call succeeded. With resume >= 0 the step goes on after
   slave ``resume``'s doStep (which asked to terminate the simulation): the earlier slaves have taken it. */
static int macro_step(const bc_slave *slaves, int64_t n_slaves, int64_t gauss_seidel, double *stacked,
                      int64_t n_sig, double t, double h, int64_t resume, int64_t finite, bc_outcome *out)
{
    if (resume < 0) memcpy(stacked + n_sig, stacked, (size_t)n_sig * sizeof(double));
    int st;
    for (int64_t i = resume < 0 ? 0 : resume; i < n_slaves; ++i) {
        const bc_slave *s = &slaves[i];
        if (i == resume) {
            if (gauss_seidel && (st = bc_get_outputs(s)) > BC_WARNING) return bc_failed(out, i, BC_GET, st);
            continue;
        }
        if (s->n_gather) {
            bc_gather_inputs(s, stacked, n_sig, finite);
            int64_t function = BC_SET;
            st = s->n_der ? bc_set_with_derivatives(s, &function) : bc_set_inputs(s);
            if (st > BC_WARNING) return bc_failed(out, i, function, st);
        }
        if ((st = do_step(s, t, h, out)) > BC_WARNING || st < 0) return bc_failed(out, i, BC_DO_STEP, st);
        if (gauss_seidel && (st = bc_get_outputs(s)) > BC_WARNING) return bc_failed(out, i, BC_GET, st);
        if (gauss_seidel && finite) finite = outputs_finite(s);
    }
    if (!gauss_seidel)
        for (int64_t i = 0; i < n_slaves; ++i)
            if ((st = bc_get_outputs(&slaves[i])) > BC_WARNING) return bc_failed(out, i, BC_GET, st);
    return 0;
}

/*
 * Run macro steps n_first .. n_first + n_steps - 1 (t = t0 + n h); after each, copy the signals
 * (n_sig of them) into the next row of ``rows`` (n_steps x n_sig, or NULL). Returns the steps done.
 * With resume >= 0 the first step goes on after that slave's doStep (see macro_step).
 * Before step j, the manipulators' values of row j of ``writes`` (n_steps x n_writes) go into the
 * signals at ``write_at`` (in that order: a later one of the same signal wins), as the manipulators
 * write them before each step of the Python loop.
 */
int64_t bc_run(const bc_slave *slaves, int64_t n_slaves, int64_t gauss_seidel, double *stacked, int64_t n_sig,
               int64_t n_outputs, double t0, double h, int64_t n_first, int64_t n_steps, double *rows,
               int64_t resume, bc_outcome *out, int64_t n_writes, const int64_t *write_at, const double *writes)
{
    memset(out, 0, sizeof *out);
    /* whether stacked is finite at each step's start: checked here (with the values written), then the
       outputs after every step (the loop stops on a non-finite one); the other signals stay as they
       are within the call, or take the written values */
    const int64_t finite_start = bc_all_finite(stacked, 2 * n_sig)
                                 && (!n_writes || bc_all_finite(writes, n_steps * n_writes));
    for (int64_t j = 0; j < n_steps; ++j) {
        double t = t0 + (double)(n_first + j) * h;
        for (int64_t i = 0; i < n_writes; ++i) stacked[write_at[i]] = writes[j * n_writes + i];
        if (macro_step(slaves, n_slaves, gauss_seidel, stacked, n_sig, t, h, j ? -1 : resume, finite_start, out))
            break;
        int finite = 1;
        for (int64_t k = 0; k < n_outputs; ++k)
            if (!isfinite(stacked[k])) { finite = 0; break; }
        if (!finite) { out->what = BC_NONFINITE; break; }
        if (rows) memcpy(rows + j * n_sig, stacked, (size_t)n_sig * sizeof(double));
        out->done = j + 1;
    }
    return out->done;
}

/*
 * The typed ports, converted as TypedGroup converts them (orchestrator/typed_ports.py): into an FMU,
 * Float32 as it is (the float64 rounded to the nearest float32) and the others rounded to the nearest
 * integer (np.rint: halves to even), then cast to the C type; a Boolean is then whether that is
 * nonzero. A group with a value its C type does not hold (which a C cast leaves undefined, and numpy
 * converts with a warning) is converted by the group itself, in Python (bc_typed.convert). Out of an
 * FMU every value becomes its float64 (an FMI 3.0 Boolean 0 or 1, an FMI 2.0 one its int), after the
 * members of a 64-bit integer group
 * that are checked are found to lie within +-2**53.
 */
#define BC_EXACT_INT 9007199254740992LL /* 2**53 */
#define BC_FROM(T, CONVERT) { T *d = g->native; for (int64_t j = 0; j < g->n; ++j) d[j] = (T)(CONVERT); } break
#define BC_TO(T) { const T *v = g->native; for (int64_t j = 0; j < g->n; ++j) out[j] = (double)v[j]; } break

static void typed_from_signals(const bc_typed *g, const double *buf)
{
    const double *v = buf + g->lo;
    switch (g->ctype) {
    case BC_F32: BC_FROM(float, v[j]);
    case BC_I8: BC_FROM(int8_t, rint(v[j]));
    case BC_U8: BC_FROM(uint8_t, rint(v[j]));
    case BC_I16: BC_FROM(int16_t, rint(v[j]));
    case BC_U16: BC_FROM(uint16_t, rint(v[j]));
    case BC_I32: BC_FROM(int32_t, rint(v[j]));
    case BC_U32: BC_FROM(uint32_t, rint(v[j]));
    case BC_I64: BC_FROM(int64_t, rint(v[j]));
    case BC_U64: BC_FROM(uint64_t, rint(v[j]));
    case BC_BOOL: BC_FROM(uint8_t, rint(v[j]) != 0.0);
    }
}

/* Whether every value of input group ``g`` in ``buf`` converts to its C type by a defined cast. */
static int typed_convertible(const bc_typed *g, const double *buf)
{
    double lo, hi; /* the rounded value must lie in [lo, hi), or be finite with a finite float32 */
    switch (g->ctype) {
    case BC_BOOL: return 1;
    case BC_F32:
        for (int64_t j = 0; j < g->n; ++j)
            if (isfinite(buf[g->lo + j]) && !isfinite((float)buf[g->lo + j])) return 0;
        return 1;
    case BC_I8: lo = -0x1p7; hi = 0x1p7; break;
    case BC_U8: lo = 0.0; hi = 0x1p8; break;
    case BC_I16: lo = -0x1p15; hi = 0x1p15; break;
    case BC_U16: lo = 0.0; hi = 0x1p16; break;
    case BC_I32: lo = -0x1p31; hi = 0x1p31; break;
    case BC_U32: lo = 0.0; hi = 0x1p32; break;
    case BC_I64: lo = -0x1p63; hi = 0x1p63; break;
    default: lo = 0.0; hi = 0x1p64; break;
    }
    for (int64_t j = 0; j < g->n; ++j) {
        const double r = rint(buf[g->lo + j]);
        if (!(r >= lo && r < hi)) return 0; /* (NaN too) */
    }
    return 1;
}

/* The first checked member of 64-bit integer group ``g`` beyond +-2**53, or -1. */
static int64_t typed_inexact(const bc_typed *g)
{
    for (int64_t k = 0; k < g->n_check; ++k) {
        const int64_t j = g->check[k];
        if (g->ctype == BC_U64 ? ((const uint64_t *)g->native)[j] > (uint64_t)BC_EXACT_INT
                               : ((const int64_t *)g->native)[j] > BC_EXACT_INT
                                     || ((const int64_t *)g->native)[j] < -BC_EXACT_INT)
            return j;
    }
    return -1;
}

static void typed_to_signals(const bc_typed *g, double *buf)
{
    double *out = buf + g->lo;
    switch (g->ctype) {
    case BC_F32: BC_TO(float);
    case BC_I8: BC_TO(int8_t);
    case BC_U8: BC_TO(uint8_t);
    case BC_I16: BC_TO(int16_t);
    case BC_U16: BC_TO(uint16_t);
    case BC_I32: BC_TO(int32_t);
    case BC_U32: BC_TO(uint32_t);
    case BC_I64: BC_TO(int64_t);
    case BC_U64: BC_TO(uint64_t);
    case BC_BOOL: { const uint8_t *v = g->native; for (int64_t j = 0; j < g->n; ++j) out[j] = v[j] != 0; } break;
    }
}

static int typed_call(const bc_slave *s, const bc_typed *g)
{
    if (s->fmi3) return ((fmi3_typed)g->call)(s->component, g->refs, (size_t)g->n, g->native, (size_t)g->n);
    return ((fmi2_typed)g->call)(s->component, g->refs, (size_t)g->n, g->native);
}

static int typed_failed(const bc_slave *s, int64_t group, int64_t member, int status)
{
    s->typed_failed[0] = group;
    s->typed_failed[1] = member;
    return status;
}

/* One fmi*Set<Type> per typed input group, each after its values are converted. */
static int set_typed(const bc_slave *s)
{
    int st = 0;
    for (int64_t k = 0; k < s->n_typed_in; ++k) {
        const bc_typed *g = &s->typed_in[k];
        if (typed_convertible(g, s->in_buf)) typed_from_signals(g, s->in_buf);
        else if (((bc_convert)g->convert)(k)) return typed_failed(s, k, -1, BC_RAISED);
        if ((st = typed_call(s, g)) > BC_WARNING) return typed_failed(s, k, -1, st);
    }
    return st;
}

/* One fmi*Get<Type> per typed output group, each converted into the signals after its check. */
static int get_typed(const bc_slave *s)
{
    int st = 0;
    for (int64_t k = 0; k < s->n_typed_out; ++k) {
        const bc_typed *g = &s->typed_out[k];
        if ((st = typed_call(s, g)) > BC_WARNING) return typed_failed(s, k, -1, st);
        const int64_t beyond = g->n_check ? typed_inexact(g) : -1;
        if (beyond >= 0) return typed_failed(s, k, beyond, BC_INEXACT);
        typed_to_signals(g, s->out_buf);
    }
    return st;
}

/* The ABI of this file, checked by the binding before use. */
int64_t bc_abi(void)
{
    return 1000 * (int64_t)sizeof(bc_slave) + (int64_t)sizeof(bc_outcome) + 1000000 * 6
           + 100000000 * (int64_t)sizeof(bc_typed);
}
