"""Export of a pythonfmu unit slave to generated C: the core's matrices as straight-line code.

For each unit the slave's own ``build_unit`` runs under :mod:`bogie_native.trace`
with every Real and Integer parameter a traced symbol (and the speed v one
too), and with the tracer's :class:`~bogie_core.numeric.Numbers`, so the core
builds its unit exactly as the pythonfmu FMU does. From that unit's public
surface the exporter takes, per contact region
(:meth:`~bogie_core.partition.BlockStepper.region_matrices`), what one exact step needs:

* ``A`` (2n × 2n), the state matrix, and ``L`` (4n × n_in), the stacked
  forcing maps;
* ``OB`` = output matrix · basis matrix (n_out × (2n + n_in)): the outputs
  over [z; x_in];
* ``SW`` = switch rows · basis matrix: (y_r, ẏ_r, ÿ_r) of the contact;
* the flange law's (k_r, c_r, δ), and the initial state z0 of the parameters;

and the structural tables (:class:`~bogie_core.partition.BlockTables`: input map P,
shift generator D, relative rows) and the in-step assessment's data
(:meth:`~bogie_core.units.WheelsetUnit.assessment`).
The C runtime (``runtime.c``) turns them into step matrices with a matrix
exponential at the instance's speed and step, as :mod:`bogie_core.partition`
does. Structural choices (a string or integer parameter that changes the
model's shape) are traced once per *variant*; the generated ``select``
picks the variant whose fixed values and guards hold at instantiation.
"""

from __future__ import annotations

import functools
import hashlib
import re
import tempfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from bogie_core import limits, parameters, partition
from bogie_core.numeric import Numbers
from bogie_core.units import InStepAssessment
from bogie_fmu_base.unit_slave import TIMING_PARAMETER

from . import trace
from .trace import Emitter, Graph, Sym


@dataclass
class Refusal:
    """A String parameter value the native FMU does not support: one of ``supported`` or the message."""

    parameter: str
    supported: str | tuple[str, ...]
    message: str

    @property
    def values(self) -> tuple[str, ...]:
        """The supported values."""
        return (self.supported,) if isinstance(self.supported, str) else tuple(self.supported)


@dataclass
class NativeSpec:
    """What the exporter needs to know about one FMU beyond its slave class."""

    name: str
    slave: type
    variants: list[dict[str, Any]] = field(default_factory=lambda: [{}])
    refusals: list[Refusal] = field(default_factory=list)
    speed_port: str | None = None  # the input that is the running speed v (WheelRail)
    #: parameters without effect here by design (their feature is refused through ``refusals``)
    ignored: tuple[str, ...] = ()
    track: bool = False  # samples a track_file along s = x + ∫v dt (WheelRail)
    #: parameters the runtime reads itself (the sub-step rule: samples per wavelength, longest sub-step);
    #: traced as plain values, validated by the runtime as the core does
    runtime: tuple[str, ...] = ()
    #: String parameters that name a file the runtime reads itself (the profile law's table): traced with the
    #: file the function writes into the given folder (its numbers are the runtime's input, not traced)
    placeholders: dict[str, Callable[[Path], Path]] = field(default_factory=dict)
    #: (parameter, value, linear value): the variant fixed value that selects the nonlinear path of the profile
    #: contact law (WheelRail), and the value of the variant whose matrices are its linear part at the law's
    #: Jacobian (the contact law's parameters set to those of ProfileContactLaw.centred by the runtime)
    profile: tuple[str, str, str] | None = None


@dataclass
class Variant:
    """One traced structure of a unit."""

    fixed: dict[str, Any]
    graph: Graph
    n: int
    n_e: int
    n_F: int
    n_in: int
    n_ext: int
    contacts: list[tuple[int, int, tuple]]
    P: np.ndarray
    D: np.ndarray
    REL: np.ndarray
    regions: list[tuple[int, ...]]
    mats: dict[tuple, dict[str, np.ndarray]]
    z0: list
    law: list
    guards: list[trace.Guard]
    plan: dict[str, Any] = field(default_factory=dict)  # in-step assessment (see _assessment_plan)
    #: the profile contact law's variant: the inverse masses of the nonlinear path's extra force, and its unit's
    #: linear contact law (LINEAR_LAW order)
    minv: list | None = None
    linear_law: list | None = None
    #: the symbols' traced values (graph.symbols order)
    values: list[float] = field(default_factory=list)


@dataclass
class Var:
    """One model variable of the FMU (as the pythonfmu slave registers it)."""

    vr: int
    name: str
    type: str  # 'R', 'I', 'S'
    kind: str  # 'p', 'i', 'o'
    index: int  # in p[] (Real/Integer parameters), s[] (String parameters), ports[] or out[]
    start: Any


def slave_instance(cls: type) -> Any:
    """A pythonfmu slave instance for reading its variables and model description."""
    return cls(instance_name="native-export", resources=None)


def variables(slave: Any) -> list[Var]:
    """The slave's variables with their place in the native runtime's arrays."""
    out: list[Var] = []
    count: dict[tuple[str, bool], int] = {}
    for d in slave.declared():
        place = (d.kind, d.type == "S")  # Strings have their own array s[], Real and Integer parameters p[]
        out.append(Var(d.vr, d.name, d.type, d.kind, count.get(place, 0), d.value))
        count[place] = count.get(place, 0) + 1
    return out


def _as_float_table(a: np.ndarray, what: str) -> np.ndarray:
    if any(isinstance(x, Sym) for x in np.ravel(a)):
        raise trace.TraceLost(f"{what} depends on parameters; the runtime expects it structural")
    return np.array(a, dtype=float)


def traced_numbers(graph: Graph) -> Numbers:
    """The core's assembly on Syms: object arrays, and the branches on the state (the initial contact
    region, which the runtime finds itself) not taken as guards."""
    return Numbers(object, functools.partial(trace.unguarded, graph))


def trace_variant(spec: NativeSpec, fixed: dict[str, Any]) -> Variant:
    """Run the slave's ``build_unit`` with traced parameters (``fixed`` ones as given) and collect the matrices."""
    with tempfile.TemporaryDirectory(prefix="bogie-native-") as folder:
        return _trace_variant(spec, fixed, Path(folder))


def _trace_variant(spec: NativeSpec, fixed: dict[str, Any], folder: Path) -> Variant:
    slave = slave_instance(spec.slave)
    graph = Graph()
    values: list[float] = []

    def symbol(name: str, value: float) -> Sym:
        values.append(float(value))
        return trace.symbol(graph, name, value)

    with trace.tracing(graph):
        for var in variables(slave):
            if var.kind != "p":
                continue
            value = fixed.get(var.name, var.start)
            if var.type == "S" and var.name in spec.placeholders and var.name not in fixed:
                slave.assign(var.vr, str(spec.placeholders[var.name](folder)))
            elif var.type == "S":
                slave.assign(var.vr, value)
            elif var.name in spec.runtime or var.name == TIMING_PARAMETER:
                slave.assign(var.vr, value)  # read by the runtime at every step, not part of any matrix
                symbol(var.name, value)  # keeps symbol index == p index
            elif var.name in fixed and isinstance(value, int) and var.type == "I":
                slave.assign(var.vr, value)  # structural: traced as this plain integer
                symbol(var.name, value)  # keeps symbol index == p index
            else:
                slave.assign(var.vr, symbol(var.name, value))
        v = symbol("v", 55.0) if spec.speed_port else 1.0
        unit = slave.build_unit(traced_numbers(graph))
        st = unit.stepper
        tables, n = st.tables, st.n
        lay = tables.layout
        contacts = [(c.iy, c.ir, (c.law.k_r, c.law.c_r, c.law.delta)) for c in tables.contacts]
        if len(contacts) > 1:
            raise NotImplementedError("the native runtime handles at most one wheel-rail contact per unit")
        mats = {}
        for region in tables.regions:
            m = st.region_matrices(region, v)
            OB = unit.output_matrix(region, v) @ m.B
            mats[region] = {"A": m.A, "L": m.L, "OB": OB, "SW": m.SW}
        z0 = list(st.z)
        minv, linear_law = _profile_data(spec, fixed, unit, contacts)
    plan = _assessment_plan(spec, unit, unit.assessment(), OB.shape[0])
    return Variant(fixed, graph, n, lay.n_e, lay.n_F, lay.n_in, tables.n_ext, contacts,
                   _as_float_table(tables.P, "input map"), _as_float_table(tables.D, "shift generator"),
                   _as_float_table(tables.REL, "relative rows"), list(tables.regions), mats, z0,
                   [x for c in contacts for x in c[2]], list(graph.guards), plan, minv, linear_law, values)


def is_profile(spec: NativeSpec, fixed: dict[str, Any]) -> bool:
    """Is the variant ``fixed`` the one of the profile contact law (the runtime's nonlinear path)?"""
    return spec.profile is not None and fixed.get(spec.profile[0]) == spec.profile[1]


#: The contact law's fields that are parameters of the conicity model (ContactLaw.from_params), which the profile
#: model's linear part sets to the centred law's (ProfileContactLaw.centred): its linear part is the conicity
#: variant's matrices at those values (checked by :func:`check_linear_part`).
LINEAR_LAW = ("f_xi", "f_eta", "lambda_e", "k_gy", "k_gpsi", "k_r", "delta", "c_r")


def _profile_data(spec: NativeSpec, fixed: dict[str, Any], unit: Any,
                  contacts: list) -> tuple[list | None, list | None]:
    """(the inverse masses, the unit's linear contact law) of the profile variant, traced; (None, None) for another
    variant. The runtime adds the rest of the law (profile.c)."""
    if not is_profile(spec, fixed):
        return None, None
    if getattr(unit, "profile", None) is None:
        raise NotImplementedError(f"{spec.name}: {spec.profile[0]} = {spec.profile[1]!r} does not build the "
                                  "unit of a profile contact law")
    laws = [x for c in contacts for x in c[2]]
    if len(contacts) != 1 or any(isinstance(x, Sym) for x in laws) or laws[0] != 0.0 or laws[1] != 0.0:
        raise NotImplementedError(f"{spec.name}: the profile variant's unit has a flange law; the native runtime "
                                  "steps it without one")
    return list(unit.stepper.inverse_masses), [getattr(unit.law, name) for name in LINEAR_LAW]


def linear_variant(spec: NativeSpec, variants: list[Variant], k: int) -> int:
    """The index of the variant whose matrices are the linear part of the profile variant k."""
    want = {**variants[k].fixed, spec.profile[0]: spec.profile[2]}
    return next(j for j, var in enumerate(variants) if var.fixed == want)


def check_linear_part(spec: NativeSpec, variants: list[Variant], k: int, rtol: float = 1e-12) -> None:
    """The profile variant k's traced matrices (its unit's linear contact law the placeholder table's centred
    law) equal those of its linear variant with the contact law's parameters set to that law: so the runtime
    may step the linear variant's matrices at the centred law of any table."""
    prof, lin = variants[k], variants[linear_variant(spec, variants, k)]
    if prof.graph.symbols != lin.graph.symbols or prof.regions != lin.regions:
        raise NotImplementedError(f"{spec.name}: the profile variant's parameters differ from its linear variant's")
    values = list(prof.values)
    for name, x in zip(LINEAR_LAW, trace.evaluate(prof.graph, prof.linear_law, prof.values)):
        values[lin.graph.symbols.index(name)] = x
    for region in prof.regions:
        for key, mat in prof.mats[region].items():
            want = np.array(trace.evaluate(prof.graph, list(np.ravel(mat)), prof.values))
            got = np.array(trace.evaluate(lin.graph, list(np.ravel(lin.mats[region][key])), values))
            if not np.allclose(got, want, rtol=rtol, atol=rtol * max(np.abs(want).max(initial=0.0), 1e-300)):
                raise NotImplementedError(f"{spec.name}: the profile variant's {key} in region {region} is not its "
                                          "linear variant's at the centred law")


def _assessment_plan(spec: NativeSpec, unit: Any, assessment: InStepAssessment, n_lin: int) -> dict[str, Any]:
    """Where the in-step assessment's outputs go (fmus/README.md, "In-step extrema"), and its exported data.

    The outputs are the output matrix's rows (``LINEAR``), the extremes ``x_max``/``x_min`` of the tracked
    rows and, for a unit with the 20 Hz low-pass (WheelRail), ``H_lp``, ``H_2m``, ``H_2m_max``, ``H_2m_min``.
    Any other output is refused: the native FMU never has a different interface.
    """
    outputs, linear = list(type(unit).OUTPUTS), list(type(unit).LINEAR)
    if n_lin != len(linear) or outputs[:n_lin] != linear:
        raise NotImplementedError(f"{spec.name}: the output matrix has {n_lin} rows, not the {len(linear)} "
                                  "linear outputs")
    tracked = list(type(unit).TRACKED)
    plan: dict[str, Any] = {"n_lin": n_lin, "trk": list(assessment.tracked),
                            "out_trk": [outputs.index(f"{n}_{e}") for n in tracked for e in ("max", "min")],
                            "lowpass": None, "substeps": False, "port_D": None, "window": 0.0}
    covered = set(linear) | {outputs[k] for k in plan["out_trk"]}
    if assessment.lowpass is not None:
        plan["lowpass"] = _as_float_table(assessment.lowpass, "low-pass matrix")
        plan["window"] = float(assessment.window)
        plan["out_lp"] = [outputs.index(n) for n in ("H_lp", "H_2m", "H_2m_max", "H_2m_min")]
        covered |= {"H_lp", "H_2m", "H_2m_max", "H_2m_min"}
    if assessment.substeps:
        if tuple(spec.runtime) != ("samples_per_wavelength", "sample_step_max_s"):
            raise NotImplementedError(f"{spec.name}: sub-steps need runtime = (samples_per_wavelength, "
                                      "sample_step_max_s)")
        plan["substeps"] = True
        plan["port_D"] = assessment.port_shift
    missing = [n for n in outputs if n not in covered]
    if missing:
        raise NotImplementedError(f"{spec.name}: outputs {missing} are not computed by the native runtime "
                                  "(docs/native.md)")
    return plan


# -- C emission ---------------------------------------------------------------------------------------
def _c_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _table(name: str, a: np.ndarray) -> str:
    flat = np.ravel(a)
    body = ", ".join(trace.c_literal(float(x)) for x in flat) if len(flat) else "0.0"
    return f"static const double {name}[] = {{{body}}};"


def _designated(fields: list[tuple[str, Any]]) -> str:
    """A C designated initializer ``{.name = value, ...}``: a misnamed field does not compile, and no field
    can land in another's place (tests/native/test_generated_layout.py checks every field is named)."""
    return "{" + ", ".join(f".{name} = {value}" for name, value in fields) + "}"


def _fill(em: Emitter, target: str, a: np.ndarray) -> list[str]:
    """Assignments of the non-zero entries of ``a`` (row-major) into ``target``."""
    lines = []
    for k, x in enumerate(np.ravel(a)):
        if isinstance(x, Sym) or x != 0:
            lines.append(f"    {target}[{k}] = {em.expr(x)};")
    return lines


def _guard_message(graph: Graph, g: trace.Guard, var_names: list[str]) -> str:
    names = sorted(set(graph.depends(g.a)) | set(graph.depends(g.b)))
    a_key, b_key = graph.nodes[g.a], graph.nodes[g.b]
    op = {"lt": "<", "le": "<=", "gt": ">", "ge": ">=", "eq": "==", "ne": "!="}[g.op]
    neg = {"<": ">=", "<=": ">", ">": "<=", ">=": "<", "==": "!=", "!=": "=="}
    want = op if g.outcome else neg[op]
    if a_key[0] == "sym" and b_key[0] in ("const", "sym"):
        rhs = trace.c_literal(b_key[1]) if b_key[0] == "const" else graph.symbols[b_key[1]]
        return f"{graph.symbols[a_key[1]]} %s: expected {graph.symbols[a_key[1]]} {want} {rhs}"
    return f"{', '.join(names)}: outside the structure the native FMU was generated for"


def unused_parameters(spec: NativeSpec, variants: list[Variant], p_names: list[str]) -> list[str]:
    """Parameters that no traced matrix, initial state, guard or variant condition depends on."""
    used = {name for var in variants for name in var.fixed} | {*spec.runtime, TIMING_PARAMETER}
    for var in variants:
        roots = [x for m in var.mats.values() for a in m.values() for x in np.ravel(a)] + var.law + var.z0
        for x in roots:
            if isinstance(x, Sym):
                used.update(var.graph.depends(x.node))
        for g in var.guards:
            used.update(var.graph.depends(g.a) + var.graph.depends(g.b))
    return [n for n in p_names if n not in used and n not in spec.ignored]


def emit_unit(spec: NativeSpec, variants: list[Variant], vars_: list[Var], guid: str, experiment) -> str:
    """The generated C file of one unit (tables, matrix functions, variant selection, variables)."""
    p_names = [v.name for v in vars_ if v.kind == "p" and v.type != "S"]
    s_names = [v.name for v in vars_ if v.kind == "p" and v.type == "S"]
    outputs = [v.name for v in vars_ if v.kind == "o"]
    ports = [v.name for v in vars_ if v.kind == "i"]
    sym_expr = {i: f"p[{i}]" for i in range(len(p_names))}
    sym_expr[len(p_names)] = "v"
    L = ["/* Generated by bogie_native.export from the core's own assembly: do not edit. */",
         '#include "bogie_native.h"', "#include <math.h>", "#include <stdio.h>", "#include <string.h>", ""]
    for k, var in enumerate(variants):
        L += [_table(f"P{k}", var.P), _table(f"D{k}", var.D), _table(f"REL{k}", var.REL)]
        if var.minv is not None:  # the profile variant: its linear variant's matrices at the runtime's parameters
            check_linear_part(spec, variants, k)
            j = linear_variant(spec, variants, k)
            for r in range(len(var.regions)):
                L += [f"static void mats{k}_{r}(const double *p, double v, double *A, double *L, double *OB, "
                      "double *SW, double *law)", "{", f"    mats{j}_{r}(p, v, A, L, OB, SW, law);", "}", ""]
        for r, region in enumerate(var.regions if var.minv is None else ()):
            em = Emitter(var.graph, sym_expr)
            body: list[str] = []
            m = var.mats[region]
            for key in ("A", "L", "OB", "SW"):
                body += _fill(em, key, m[key])
            for j, x in enumerate(var.law):
                body.append(f"    law[{j}] = {em.expr(x)};")
            L += [f"static void mats{k}_{r}(const double *p, double v, double *A, double *L, double *OB, double *SW,"
                  f" double *law)", "{", "    (void)p; (void)v; (void)A; (void)L; (void)SW; (void)law;",
                  *em.lines, *body, "}", ""]
        em = Emitter(var.graph, sym_expr)
        body = [f"    z[{j}] = {em.expr(x)};" for j, x in enumerate(var.z0)]
        L += [f"static void init{k}(const double *p, double *z)", "{", "    (void)p; (void)z;", *em.lines, *body, "}",
              ""]
        em = Emitter(var.graph, sym_expr)
        checks = []
        for g in var.guards:
            cond = em.guard(g)
            msg = _guard_message(var.graph, g, p_names)
            names = sorted(set(var.graph.depends(g.a)) | set(var.graph.depends(g.b)))
            if "%s" in msg:
                first = p_names.index(names[0]) if names and names[0] in p_names else 0
                fmt = msg.replace("%s", "= %.17g")
                checks.append(f"    if (!{cond}) {{ snprintf(msg, len, {_c_string(fmt)}, p[{first}]); "
                              "return 0; }")
            else:
                checks.append(f"    if (!{cond}) {{ snprintf(msg, len, \"%s\", {_c_string(msg)}); return 0; }}")
        conds = []
        for name, value in var.fixed.items():
            if name in s_names:
                conds.append(f"strcmp(s[{s_names.index(name)}], {_c_string(value)}) == 0")
            elif name in p_names and isinstance(value, int):
                conds.append(f"p[{p_names.index(name)}] == {float(value)!r}")
        L += [f"static int guards{k}(const double *p, char *msg, size_t len)", "{",
              "    (void)p; (void)msg; (void)len;",
              *em.lines, *checks, "    return 1;", "}", "",
              f"static int fixed{k}(const double *p, const char *const *s)", "{", "    (void)p; (void)s;",
              f"    return {' && '.join(conds) if conds else '1'};", "}", ""]
    # variant selection and refusals
    L += ["static int select_variant(const double *p, const char *const *s, char *msg, size_t len)", "{",
          "    int first = 1;", "    char scratch[256];", "    (void)s;"]
    for ref in spec.refusals:
        i = s_names.index(ref.parameter)
        known = " && ".join(f"strcmp(s[{i}], {_c_string(value)}) != 0" for value in ref.values)
        L.append(f"    if ({known}) {{ snprintf(msg, len, "
                 f"\"{ref.parameter} = '%s': %s\", s[{i}], {_c_string(ref.message)}); return -1; }}")
    # a parameter the pythonfmu FMU has and the traced core does not use: only its start value is the same model
    p_start = {v.name: float(v.start) for v in vars_ if v.kind == "p" and v.type != "S"}
    for name in unused_parameters(spec, variants, p_names):
        i, start = p_names.index(name), trace.c_literal(p_start[name])
        L.append(f"    if (p[{i}] != {start}) {{ snprintf(msg, len, \"{name} = %.17g: not computed by the native "
                 f"{spec.name}; only its default {p_start[name]:g} is accepted (the pythonfmu {spec.name} takes "
                 f"other values)\", p[{i}]); return -1; }}")
    for k in range(len(variants)):
        L += [f"    if (fixed{k}(p, s)) {{",
              f"        if (guards{k}(p, first ? msg : scratch, first ? len : sizeof scratch)) return {k};",
              "        first = 0;", "    }"]
    labels = "; ".join(", ".join(f"{k} = {v!r}" for k, v in var.fixed.items()) for var in variants)
    none = _c_string("no native variant for these values; supported: " + labels)
    L += [f"    if (first) snprintf(msg, len, \"%s\", {none});",
          "    return -1;", "}", ""]
    # the profile variant's inverse masses (the nonlinear path's extra force, profile.c)
    L += ["static void inverse_mass(int variant, const double *p, double *w)", "{", "    (void)p; (void)w;",
          "    switch (variant) {"]
    for k, var in enumerate(variants):
        if var.minv is not None:
            em = Emitter(var.graph, sym_expr)
            body = [f"        w[{j}] = {em.expr(x)};" for j, x in enumerate(var.minv)]
            L += [f"    case {k}: {{", *("    " + line for line in em.lines), *body, "        break;", "    }"]
    L += ["    default: break;", "    }", "}", ""]
    # layouts
    L.append("static const bn_layout LAYOUTS[] = {")
    for k, var in enumerate(variants):
        iy, ir = (var.contacts[0][0], var.contacts[0][1]) if var.contacts else (-1, -1)
        L.append("    " + _designated([
            ("n", var.n), ("n_e", var.n_e), ("n_F", var.n_F), ("n_in", var.n_in), ("n_ext", var.n_ext),
            ("nc", len(var.contacts)), ("iy", iy), ("ir", ir), ("n_regions", len(var.regions)),
            ("profile", 1 if var.minv is not None else 0),
            ("P", f"P{k}"), ("D", f"D{k}"), ("REL", f"REL{k}")]) + ",")
    L += ["};", ""]
    L += ["static void matrices(int variant, int region, const double *p, double v, double *A, double *L, double *OB,",
          "                     double *SW, double *law)", "{", "    switch (variant * 4 + region) {"]
    for k, var in enumerate(variants):
        for r in range(len(var.regions)):
            L.append(f"    case {k * 4 + r}: mats{k}_{r}(p, v, A, L, OB, SW, law); break;")
    L += ["    default: break;", "    }", "}", "",
          "static void initial(int variant, const double *p, double *z)", "{", "    switch (variant) {"]
    for k in range(len(variants)):
        L.append(f"    case {k}: init{k}(p, z); break;")
    L += ["    default: break;", "    }", "}", ""]
    # variables
    L.append("static const bn_var VARS[] = {")
    for v in vars_:
        L.append("    " + _designated([("vr", v.vr), ("type", f"'{v.type}'"), ("kind", f"'{v.kind}'"),
                                         ("index", v.index), ("name", _c_string(v.name))]) + ",")
    L += ["};", ""]
    L.append("static const double P_START[] = {" + (", ".join(trace.c_literal(float(v.start)) for v in vars_
                                                              if v.kind == "p" and v.type != "S") or "0.0") + "};")
    L.append("static const char *const S_START[] = {" + (", ".join(_c_string(v.start) for v in vars_
                                                                    if v.kind == "p" and v.type == "S") or "0") + "};")
    L.append("static const double IN_START[] = {" + (", ".join(trace.c_literal(float(v.start)) for v in vars_
                                                               if v.kind == "i") or "0.0") + "};")

    def out_index(name: str) -> int:
        return outputs.index(name) if name in outputs else -1

    def s_index(name: str) -> int:
        return s_names.index(name) if name in s_names else -1

    def p_index(name: str) -> int:
        return p_names.index(name) if name in p_names else -1

    n_out = len(outputs)
    plan = variants[0].plan
    if any(var.plan["trk"] != plan["trk"] or var.plan["out_trk"] != plan["out_trk"] for var in variants):
        raise NotImplementedError(f"{spec.name}: the tracked outputs differ between variants")
    n_ports = len(ports)
    L += [f"static const int TRK[] = {{{', '.join(map(str, plan['trk'])) or '0'}}};",
          f"static const int OUT_TRK[] = {{{', '.join(map(str, plan['out_trk'])) or '0'}}};",
          _table("PORT_D", plan["port_D"] if plan["port_D"] is not None else np.zeros(0)),
          _table("LP_AUG", plan["lowpass"] if plan["lowpass"] is not None else np.zeros(0))]
    out_lp = plan.get("out_lp", [-1, -1, -1, -1])
    if plan["lowpass"] is not None and plan["lowpass"].shape != (9, 9):
        raise NotImplementedError(f"{spec.name}: the low-pass matrix is {plan['lowpass'].shape}, expected 9 x 9")
    if plan["port_D"] is not None and plan["port_D"].shape != (n_ports, n_ports):
        raise NotImplementedError(f"{spec.name}: port shift generator of the wrong shape")
    from .structure import derive_structure, feedthrough_matrix

    reaches = feedthrough_matrix(derive_structure(spec, variants)).T  # n_ports x n_out
    if reaches.shape != (n_ports, n_out):
        raise NotImplementedError(f"{spec.name}: the structure's ports or outputs differ from the variables")
    L.append("static const unsigned char REACHES[] = {" + (", ".join(str(int(x)) for x in reaches.ravel()) or "0")
             + "};")
    c = trace.c_literal
    unit = [
        ("name", _c_string(spec.name)), ("guid", _c_string(guid)),
        ("n_vars", len(vars_)), ("vars", "VARS"), ("n_p", len(p_names)), ("p_start", "P_START"),
        ("n_s", len(s_names)), ("s_start", "S_START"), ("n_ports", len(ports)), ("in_start", "IN_START"),
        ("n_out", n_out),
        ("v_port", ports.index(spec.speed_port) if spec.speed_port else -1), ("track", 1 if spec.track else 0),
        ("s_track_file", s_index("track_file")), ("p_x", p_index("x")),
        ("out_y", out_index("y")), ("out_psi", out_index("psi")), ("out_y_track", out_index("y_track")),
        ("n_variants", len(variants)), ("layouts", "LAYOUTS"), ("select", "select_variant"),
        ("matrices", "matrices"), ("initial", "initial"), ("inverse_mass", "inverse_mass"),
        ("v_min", c(parameters.V_MIN)), ("y_max", c(limits.Y_MAX)), ("psi_max", c(limits.PSI_MAX)),
        ("flange_height", c(limits.FLANGE_HEIGHT)),
        ("speed_grid", c(partition.SPEED_GRID)), ("graze_margin", c(partition.GRAZE_MARGIN)),
        ("event_rtol", c(partition.EVENT_RTOL)), ("max_events", partition.MAX_EVENTS_PER_STEP),
        ("max_refine", partition.MAX_REFINE),
        ("default_step", c(experiment[2])), ("uniform_rtol", c(_uniform_rtol())), ("run_in", c(_run_in())),
        ("n_lin", plan["n_lin"]), ("n_trk", len(plan["trk"])), ("trk", "TRK"), ("out_trk", "OUT_TRK"),
        *zip(("out_hlp", "out_h2m", "out_h2m_max", "out_h2m_min"), out_lp),
        ("substeps", 1 if plan["substeps"] else 0), ("p_spw", p_index("samples_per_wavelength")),
        ("p_step_max", p_index("sample_step_max_s")), ("port_D", "PORT_D"), ("lp_aug", "LP_AUG"),
        ("window", c(plan["window"])),
        ("reaches", "REACHES"),
        *_profile_fields(spec, outputs, p_index, s_index),
    ]
    if spec.profile is not None:
        from bogie_core.units import WheelsetUnit

        L += [f"static const int P_PROFILE[] = {{{', '.join(str(p_index(n)) for n in PROFILE_P)}}};",
              f"static const int OUT_NL[] = {{{', '.join(str(out_index(n)) for n in PROFILE_OUT)}}};",
              f"static const int P_LINEAR_LAW[] = {{{', '.join(str(p_index(n)) for n in LINEAR_LAW)}}};",
              _table("EXP_TOL", np.array(WheelsetUnit.EXPONENTIAL_TOL, dtype=float))]
    L += ["", "const bn_unit_def BN_UNIT = {", *(f"    .{name} = {value}," for name, value in unit), "};", ""]
    return "\n".join(L)


#: The parameters the profile law's runtime reads (profile.c, bogie_native.h BN_PP_*): friction, the law's axle
#: load, creep coefficients (without their table columns), lever arm, rolling radius, the masses of
#: WheelsetUnit._saturate_outputs and the flange clearance of the derailment bound.
PROFILE_P = ("mu", "P_0", "f_xi", "f_eta", "l_0", "r_0", "m_w", "I_w", "delta")
#: The outputs the profile law adds to (WheelsetUnit._saturate_outputs), in profile.h's BN_NL_* order.
PROFILE_OUT = ("der(y,2)", "der(psi,2)", "H", "F_creep", "M_creep", "F_gravity", "M_gravity")


def _profile_fields(spec: NativeSpec, outputs: list[str], p_index, s_index) -> list[tuple[str, Any]]:
    """The unit definition's fields of the profile law's runtime (-1 where the unit has none)."""
    from bogie_core.units import WheelsetUnit
    from bogie_core.wheelrail.wheelset import CENTRED_DY

    if spec.profile is None:
        return [("p_profile", "NULL"), ("out_nl", "NULL"), ("s_contact_table", -1), ("s_profile_creep", -1),
                ("p_linear_law", "NULL"), ("centred_dy", "0.0"), ("exp_tol", "NULL"), ("exp_halvings", 0),
                ("exp_speed_grid", "0.0")]
    missing = [n for n in (*PROFILE_P, *LINEAR_LAW) if p_index(n) < 0] + [n for n in PROFILE_OUT if n not in outputs]
    if missing or s_index("contact_table") < 0 or s_index("profile_creep") < 0:
        raise NotImplementedError(f"{spec.name}: the profile law's runtime needs {missing or 'its strings'}")
    if len(WheelsetUnit.EXPONENTIAL_TOL) != 4:
        raise NotImplementedError(f"{spec.name}: the exponential integrator's tolerances are not one per state")
    return [("p_profile", "P_PROFILE"), ("out_nl", "OUT_NL"), ("s_contact_table", s_index("contact_table")),
            ("s_profile_creep", s_index("profile_creep")), ("p_linear_law", "P_LINEAR_LAW"),
            ("centred_dy", trace.c_literal(CENTRED_DY)), ("exp_tol", "EXP_TOL"),
            ("exp_halvings", int(WheelsetUnit.EXPONENTIAL_HALVINGS)),
            ("exp_speed_grid", trace.c_literal(WheelsetUnit.EXPONENTIAL_SPEED_GRID))]


def _uniform_rtol() -> float:
    from bogie_core import track
    return track.UNIFORM_RTOL


def _run_in() -> float:
    from bogie_core import track
    return track.RUN_IN


def guid_in(c_text: str) -> str:
    """The GUID of a generated unit file (its ``.guid`` field)."""
    return re.search(r'^    \.guid = "([^"]*)",$', c_text, re.M).group(1)


def guid_of(c_text: str) -> str:
    """A GUID that changes with the generated code (and only then)."""
    h = hashlib.sha256(c_text.encode()).hexdigest()
    return "{" + f"{h[:8]}-{h[8:12]}-{h[12:16]}-{h[16:20]}-{h[20:32]}" + "}"


def export(spec: NativeSpec) -> tuple[str, list[Variant], list[Var]]:
    """(generated C of the unit, its traced variants, its variables)."""
    slave = slave_instance(spec.slave)
    vars_ = variables(slave)
    variants = [trace_variant(spec, fixed) for fixed in spec.variants]
    draft = emit_unit(spec, variants, vars_, "{GUID}", slave.experiment)
    guid = guid_of(draft)
    return draft.replace('"{GUID}"', f'"{guid}"'), variants, vars_
