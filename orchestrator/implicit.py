"""A linearly implicit coupling step with interface Jacobians estimated from saved FMU states.

Gauss–Seidel and Jacobi extrapolate (or, for the instances that already stepped,
interpolate) the inputs of a step from values at t_n. When a stiff mode spans an
interface (a drive rocking on its 1e8 N/m rubber joint against the frame) that
explicit coupling is unstable beyond a few ms. This algorithm makes the coupling
implicit instead: every connected input is the interpolant that reaches its
source's value at the step end (the same polynomial Gauss–Seidel uses for an
instance that already stepped, but for every input), and those end values are
solved for so that they equal what the instances then output.

Per macro step from t_n by h:

1. save the FMU state of every instance (``fmi2GetFMUstate``);
2. predictor: step every instance with the values at t_n (Jacobi inputs ``u0``),
   giving the outputs ``y0``;
3. with the interface Jacobian ``J = d y / d u`` of each instance (over one step
   h from the saved state) the end values ``s`` on the interface signals C solve
   the linear system ``(I − J·Wn)_CC s_C = y0_C + (J·(Wp·prev − u0))_C``, where
   ``u = Wn·s + Wp·prev`` are the interpolating inputs;
4. restore every state, step again with ``u(s)`` and read the outputs;
5. optional corrections: while an interface output differs from ``s_C`` by more
   than ``rtol`` of its running magnitude (a flange event, a non-linear FMU, a stale
   Jacobian), correct ``s_C`` by a chord Newton step with the same matrix and step
   again from the saved state (at most ``max_corrections`` times).

For FMUs that are linear between events over a step, J is exact and one
correction reaches the fixed point, so the coupled step map is that of the fully
implicit interface (docs/coupling.md gives its eigenvalues). J is estimated by
central differences of perturbed steps from the saved state, once at the start,
again when the step changes (a retry's half steps), when a manipulated input (a
speed) moved by more than 1 % since, and every ``refresh_every`` steps if set.

Needs ``canGetAndSetFMUstate`` of every instance; :func:`implicit_or_fallback`
falls back to Gauss–Seidel with one warning otherwise.

The largest difference between the explicit predictor's interface outputs and the implicit
solution, relative to each signal's running magnitude, is kept in
:attr:`LinearlyImplicit.stats` (``max_explicit_difference``): how far an explicit coupling
would have been off in one step. It is not an error estimate of the implicit step itself and
does not control the step.
"""

from __future__ import annotations

import fnmatch
import warnings

import numpy as np

from .algorithms import BoundInput, GaussSeidel, InputPlan, interpolation_weights

#: How an input polynomial is made from its source's values at t_n (prev) and at the step end (new):
#: "end-state": the source's Taylor polynomial about its end state, x1 + v1 (τ−h) + a1 (τ−h)²/2
#: (F1 + Ḟ1 (τ−h)); "hermite": x0 at the start, reaching x1 and v1 at the end (F0 to F1).
INTERFACES = ("end-state", "hermite")


def implicit_weights(inputs: list[BoundInput], n: int, h: float, interface: str) -> np.ndarray:
    """Weights W (len(inputs) x 2n) over ``[new signals, prev]`` of every input for a step h (s).

    A manipulated input (no source) keeps its value at t_n."""
    W = np.zeros((len(inputs), 2 * n))
    for j, b in enumerate(inputs):
        if b.source is None:
            W[j, n + b.src] = 1.0
            continue
        c, o, top = b.chain or (b.src,), b.order, b.top
        if top == 0:
            W[j, b.src] = 1.0
        elif interface == "end-state":
            # order o of sum_k new_k (τ-h)^(k) / k! at τ = 0: sum_{k>=o} new_k (-h)^(k-o) / (k-o)!
            for k in range(o, top + 1):
                W[j, c[k]] += (-h) ** (k - o) / (1.0 if k - o < 2 else 2.0)
        elif top == 1:  # hermite, force chain: F0 at the start, F1 at the end
            if o == 0:
                W[j, n + c[0]] = 1.0
            else:
                W[j, c[0]] += 1.0 / h
                W[j, n + c[0]] -= 1.0 / h
        else:  # hermite, kinematic chain: x0, then v' and a from x(h) = x1, x'(h) = v1
            if o == 0:
                W[j, n + c[0]] = 1.0
            elif o == 1:  # v' = 2 (x1 - x0) / h - v1
                W[j, c[0]] += 2.0 / h
                W[j, n + c[0]] -= 2.0 / h
                W[j, c[1]] -= 1.0
            else:  # a = 2 (v1 h - (x1 - x0)) / h^2
                W[j, c[1]] += 2.0 / h
                W[j, c[0]] -= 2.0 / (h * h)
                W[j, n + c[0]] += 2.0 / (h * h)
    return W

#: Relative size of the perturbation of an input for the Jacobian (of max(1, |u|)).
PERTURBATION = 1e-6
#: A perturbation whose largest relative output change is below MIN_CHANGE is scaled up to TARGET_CHANGE.
MIN_CHANGE, TARGET_CHANGE = 1e-6, 1e-4


def compact(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(columns, W restricted to them): the columns of ``W`` that are not all zero, so that
    ``W @ z == W_c @ z[columns]`` costs the inputs' few sources, not the whole signal vector."""
    cols = np.flatnonzero(np.any(W != 0.0, axis=0))
    return cols, np.ascontiguousarray(W[:, cols])


class CouplingFallback(UserWarning):
    """The implicit coupling cannot run with these FMUs; the master uses Gauss–Seidel instead."""


def can_save_state(slave) -> bool:
    """True if the instance declares ``canGetAndSetFMUstate`` (or a test double says ``can_save_state``)."""
    flag = getattr(slave, "can_save_state", None)
    if flag is not None:
        return bool(flag)
    cs = getattr(getattr(slave.model, "description", None), "coSimulation", None)
    return bool(getattr(cs, "canGetAndSetFMUstate", False))


class LinearlyImplicit:
    """The linearly implicit coupling step (see the module docstring).

    ``block``: glob patterns of the instances solved implicitly (default: all). Instances
    outside the block step once, Gauss–Seidel fashion, before the block if they precede its
    first member in the stepping order and after it otherwise; the block sees their new
    values (interpolated) or their values at t_n. ``rtol``: relative interface residual
    accepted without a further correction; ``max_corrections``: corrections after the first;
    ``refresh_every``: recompute the Jacobians every n steps (0: only when needed);
    ``interface``: how input polynomials are made (:data:`INTERFACES`).
    """

    name = "implicit"

    def __init__(self, rtol: float = 1e-6, max_corrections: int = 2, refresh_every: int = 0,
                 interface: str = "end-state", block: list[str] | tuple[str, ...] = ()) -> None:
        if interface not in INTERFACES:
            raise ValueError(f"interface must be one of {INTERFACES}, got {interface!r}")
        self.rtol, self.max_corrections, self.refresh_every = rtol, max_corrections, refresh_every
        self.interface, self.patterns = interface, list(block)
        self.name = "implicit-hermite" if interface == "hermite" else "implicit"  # as summary.json reports it
        self.stats = {"jacobians": 0, "corrections": 0, "unconverged_steps": 0, "max_explicit_difference": 0.0}

    # -- set-up ----------------------------------------------------------------------------------
    def prepare(self, plans: list[InputPlan], signals: np.ndarray, prev: np.ndarray, h: float) -> None:
        """Bind the plans (in stepping order) and the stacked signal vectors ([signals, prev])."""
        stacked = signals.base
        if stacked is None or prev.base is not stacked or signals.size + prev.size != stacked.size:
            raise ValueError("signals and prev must be the halves of one stacked array")
        for p in plans:
            if p.outputs is None:
                raise ValueError(f"{p.slave.name}: the implicit coupling needs the output slice of each plan")
        names = [p.slave.name for p in plans]
        inside = [not self.patterns or any(fnmatch.fnmatchcase(n, pat) for pat in self.patterns) for n in names]
        if not any(inside):
            raise ValueError(f"no instance matches the implicit block {self.patterns}")
        first = inside.index(True)
        self.pre = [p for p, i in zip(plans[:first], inside[:first]) if not i]
        self.block = [p for p, i in zip(plans, inside) if i]
        self.post = [p for k, (p, i) in enumerate(zip(plans, inside)) if not i and k > first]
        self.plans, self.signals, self.prev, self.stacked = plans, signals, prev, stacked
        self._n = signals.size
        self._block_names = {p.slave.name for p in self.block}
        self._conn = [np.array([j for j, b in enumerate(p.inputs) if b.source is not None], dtype=np.intp)
                      for p in self.block]  # connected inputs: the columns of each Jacobian
        self._manipulated = np.array(sorted({b.src for p in plans for b in p.inputs if b.source is None}),
                                     dtype=np.intp)
        self._by_step: dict[float, tuple] = {}
        self._u0 = [np.zeros(len(p.inputs)) for p in self.block]
        self._scale = np.zeros(self._n)
        self._steps = 0

    def _weights(self, h: float) -> tuple:
        """Weights of the pre and post instances (Gauss–Seidel), of the block's predictor (new values
        of the pre instances, t_n values of the rest) and of its implicit inputs, and the interface C."""
        n = self._n
        stepped: set[str] = set()
        pre = []
        for p in self.pre:
            pre.append(interpolation_weights(p.inputs, stepped, n, h))
            stepped.add(p.slave.name)
        predictor = [interpolation_weights(p.inputs, stepped, n, h) for p in self.block]
        implicit = []
        used = np.zeros(n, dtype=bool)
        for p, W in zip(self.block, predictor):
            Wi = W.copy()
            rows = [j for j, b in enumerate(p.inputs) if b.source in self._block_names]
            if rows:
                Wi[rows] = implicit_weights([p.inputs[j] for j in rows], n, h, self.interface)
                used |= np.any(Wi[rows, :n] != 0.0, axis=0)
            implicit.append(Wi)
        stepped |= self._block_names
        post = []
        for p in self.post:
            post.append(interpolation_weights(p.inputs, stepped, n, h))
            stepped.add(p.slave.name)
        connected = [compact(W[conn]) for W, conn in zip(implicit, self._conn)]  # the Jacobians' columns
        return ([compact(W) for W in pre], [compact(W) for W in predictor], implicit,
                [compact(W) for W in post], np.flatnonzero(used), connected)

    def _jacobians(self, t: float, h: float, states: list) -> list[np.ndarray]:
        """d outputs / d connected inputs of each block instance over one step h, by central
        differences of perturbed steps from the saved states (restored afterwards)."""
        jacobians = []
        keep = self.signals.copy()
        for p, conn, u0, state in zip(self.block, self._conn, self._u0, states):
            out = p.outputs
            J = np.zeros((out.stop - out.start, conn.size))
            for k, j in enumerate(conn):
                d = PERTURBATION * max(1.0, abs(u0[j]))
                for _ in range(2):  # a second time with a larger perturbation if the first drowned in round-off
                    ys = []
                    for sign in (1.0, -1.0):
                        np.copyto(p.buf, u0)
                        p.buf[j] += sign * d
                        p.slave.set_inputs()
                        p.slave.do_step(t, h)
                        p.slave.get_outputs()
                        ys.append(self.signals[out].copy())
                        p.slave.restore_state(state)
                    change = np.max(np.abs(ys[0] - ys[1]) / (np.abs(ys[0]) + np.abs(ys[1]) + 1e-300), initial=0.0)
                    if not 0.0 < change < MIN_CHANGE:
                        break
                    d *= min(TARGET_CHANGE / change, 1e8)
                J[:, k] = (ys[0] - ys[1]) / (2.0 * d)
            jacobians.append(J)
        np.copyto(self.signals, keep)
        self.stats["jacobians"] += 1
        return jacobians

    def _system(self, t: float, h: float, states: list) -> tuple:
        """(weights, J per block instance, (compact implicit weights, each instance's term through M,
        M = (I − J·Wn)_CC⁻¹)) for the step h, recomputed when needed."""
        hit = self._by_step.get(h)
        man = self.prev[self._manipulated]
        if hit is not None:
            stale = (self.refresh_every and self._steps - hit[3] >= self.refresh_every) or \
                np.any(np.abs(man - hit[2]) > 0.01 * np.maximum(np.abs(hit[2]), 1e-12))
            if not stale:
                return hit[0], hit[4], hit[5]
            weights = hit[0]
        else:
            weights = self._weights(h)
        C = weights[4]
        Js = self._jacobians(t, h, states)
        pos = {int(c): i for i, c in enumerate(C)}
        K = np.zeros((C.size, C.size))
        for p, W, J, conn in zip(self.block, weights[2], Js, self._conn):
            rows = [(i, pos[r]) for i, r in enumerate(range(p.outputs.start, p.outputs.stop)) if r in pos]
            if not rows or conn.size == 0:
                continue
            JW = J @ W[conn][:, C]  # d outputs / d s_C through the implicit inputs
            local, glob = zip(*rows)
            K[list(glob)] += JW[list(local)]
        M = np.linalg.inv(np.eye(C.size) - K)
        # s = M (y0_C + sum_p J_p,C (Wc_p z - u0_p)): each instance's term through M, once per system
        terms = []
        for p, J, conn in zip(self.block, Js, self._conn):
            rows = [(i, pos[r]) for i, r in enumerate(range(p.outputs.start, p.outputs.stop)) if r in pos]
            if rows and conn.size:
                local, glob = zip(*rows)
                terms.append(M[:, list(glob)] @ J[list(local)])
            else:
                terms.append(None)
        implicit = [compact(W) for W in weights[2]]
        system = (implicit, terms, M)
        self._by_step[h] = (weights, None, man.copy(), self._steps, Js, system)
        return weights, Js, system

    # -- stepping --------------------------------------------------------------------------------
    def _gauss_seidel(self, plans: list[InputPlan], weights: list[tuple], t: float, h: float) -> None:
        stacked = self.stacked
        for p, (cols, W) in zip(plans, weights):
            if p.inputs:
                np.dot(W, stacked[cols], out=p.buf)
                p.slave.set_inputs()
            p.slave.do_step(t, h)
            p.slave.get_outputs()

    def _step_block(self, t: float, h: float, inputs: list[np.ndarray]) -> None:
        for p, u in zip(self.block, inputs):
            if p.inputs:
                np.copyto(p.buf, u)
                p.slave.set_inputs()
            p.slave.do_step(t, h)
            p.slave.get_outputs()

    def step(self, t: float, h: float) -> None:
        """One macro step from t by h (s)."""
        prev, signals, stacked = self.prev, self.signals, self.stacked
        np.copyto(prev, signals)
        hit = self._by_step.get(h)
        weights = hit[0] if hit is not None else self._weights(h)
        pre, predictor, _, post, C, connected = weights
        self._gauss_seidel(self.pre, pre, t, h)
        for u0, (cols, W) in zip(self._u0, predictor):
            np.dot(W, stacked[cols], out=u0)
        states = [p.slave.save_state() for p in self.block]
        try:
            _, _, (implicit, terms, M) = self._system(t, h, states)
            self._step_block(t, h, self._u0)  # predictor
            y0 = signals[C]
            z = stacked.copy()  # [new values, values at t_n] as the weights expect
            z[C] = 0.0
            s = M @ y0
            for (cols, Wc), term, conn, u0 in zip(connected, terms, self._conn, self._u0):
                if term is not None:
                    s += term @ (Wc @ z[cols] - u0[conn])
            self._scale[C] = np.maximum(self._scale[C], np.abs(s))
            floor = np.maximum(self._scale[C], 1e-300)
            difference = float(np.max(np.abs(s - y0) / floor, initial=0.0))
            if difference > self.stats["max_explicit_difference"]:
                self.stats["max_explicit_difference"] = difference
            for k in range(self.max_corrections + 1):
                z[C] = s
                inputs = [W @ z[cols] for cols, W in implicit]
                for p, state in zip(self.block, states):
                    p.slave.restore_state(state)
                self._step_block(t, h, inputs)
                residual = signals[C] - s
                if np.all(np.abs(residual) <= self.rtol * floor):
                    break
                if k == self.max_corrections:
                    self.stats["unconverged_steps"] += 1
                    break
                s = s + M @ residual
                self.stats["corrections"] += 1
        finally:
            for p, state in zip(self.block, states):
                p.slave.free_state(state)
        self._gauss_seidel(self.post, post, t, h)
        self._steps += 1


def implicit_or_fallback(plans: list[InputPlan], **options) -> LinearlyImplicit | GaussSeidel:
    """The implicit coupling, or Gauss–Seidel with one :class:`CouplingFallback` warning naming the
    instances that cannot save and restore their state."""
    block = options.get("block") or ()
    missing = [p.slave.name for p in plans if not can_save_state(p.slave)
               and (not block or any(fnmatch.fnmatchcase(p.slave.name, pat) for pat in block))]
    if missing:
        warnings.warn(CouplingFallback(
            f"implicit coupling needs canGetAndSetFMUstate, which {', '.join(missing)} lack(s): "
            "using gauss-seidel instead"), stacklevel=2)
        return GaussSeidel()
    return LinearlyImplicit(**options)
