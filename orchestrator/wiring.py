"""What a system means variable by variable: expanded connections and the values the master sets.

Both the master (:class:`orchestrator.execution.Simulation`) and the SSP export
(:mod:`orchestrator.ssp`) need the same answers from a :class:`System` and the
model descriptions of its FMUs:

* :func:`expand_connections`: every variable connection, with the derivative
  chains ``x``, ``der(x)``, ``der(x,2)`` of a chained connection listed one by
  one (as far as both ends have them);
* :func:`start_values`: per instance, the parameter values and input start
  values the master sets before initialisation (shared ``[parameters]`` and
  ``[inputs]``, then the instance's own, which win).

Nothing here instantiates an FMU: ``models`` maps each instance name to an
object with ``variables`` (name -> :class:`~orchestrator.slave.Variable`) and
``variable(name)`` (raising :class:`FmuLoadError` with a suggestion), i.e. an
:class:`~orchestrator.slave.FmuModel`.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from .errors import ConfigError, FmuLoadError
from .system import MAX_DER_ORDER, System, der_name


class ModelLike(Protocol):
    """What the wiring needs of an FMU: its variables by name."""

    variables: Mapping[str, Any]

    def variable(self, name: str) -> Any: ...


@dataclass(frozen=True)
class Link:
    """One variable connection ``src`` -> ``dst`` (each (instance, variable)).

    ``order`` is its place in the derivative chain of connection ``index``,
    ``top`` the highest order connected in that chain and ``chain`` the source
    variables of orders 0..top.
    """

    src: tuple[str, str]
    dst: tuple[str, str]
    order: int = 0
    top: int = 0
    chain: tuple[str, ...] = ()
    index: int = 0


_TYPES = {"Real": ((int, float), "a number"), "Integer": ((int,), "an integer"),
          "Boolean": ((bool,), "true or false"), "String": ((str,), "a string")}


def _a(word: str) -> str:
    return f"an {word}" if word[:1] in "aeiou" else f"a {word}"


def check_value_type(var: Any, value: object, key: str) -> None:
    """Raise :class:`ConfigError` if ``value`` does not fit the FMU variable's type."""
    types, expected = _TYPES.get(var.type, ((object,), var.type))
    if not isinstance(value, types) or (isinstance(value, bool) and var.type != "Boolean"):
        raise ConfigError(key, f"{var.name} is {var.type}: expected {expected}, got {value!r}")


def check_variable(models: Mapping[str, ModelLike], inst: str, var: str, causality: str, key: str) -> Any:
    """The Real variable ``inst.var`` with ``causality``; raises :class:`ConfigError` naming ``key``."""
    try:
        v = models[inst].variable(var)
    except FmuLoadError as e:
        raise ConfigError(key, str(e)) from None
    if v.causality != causality:
        raise ConfigError(key, f"{inst}.{var} is {_a(v.causality)}, expected {_a(causality)}")
    if v.type != "Real":
        raise ConfigError(key, f"{inst}.{var} is {v.type}; only Real signals can be connected")
    return v


def chain_orders(models: Mapping[str, ModelLike], src: tuple[str, str], dst: tuple[str, str]) -> list[int]:
    """Derivative orders 0, 1, ... that both ends of a chained connection have (consecutively)."""
    orders = [0]
    src_vars, dst_vars = models[src[0]].variables, models[dst[0]].variables
    for order in range(1, MAX_DER_ORDER + 1):
        if der_name(src[1], order) in src_vars and der_name(dst[1], order) in dst_vars:
            orders.append(order)
        else:
            break
    return orders


def expand_connections(system: System, models: Mapping[str, ModelLike]) -> list[Link]:
    """Every variable connection of ``system``, derivative chains expanded, each input fed once."""
    links: list[Link] = []
    fed: set[tuple[str, str]] = set()
    for c_idx, c in enumerate(system.connections):
        key = f"connections[{c_idx}]"
        check_variable(models, *c.src, "output", f"{key}.from")
        check_variable(models, *c.dst, "input", f"{key}.to")
        orders = chain_orders(models, c.src, c.dst) if c.chain else [0]
        chain = tuple(der_name(c.src[1], o) for o in orders)
        for order in orders:
            dst = (c.dst[0], der_name(c.dst[1], order))
            if dst in fed:
                raise ConfigError(f"{key}.to", f"input {dst[0]}.{dst[1]} is connected twice")
            fed.add(dst)
            links.append(Link((c.src[0], chain[order]), dst, order, orders[-1], chain, c_idx))
    return links


def start_values(system: System, models: Mapping[str, ModelLike],
                 connected: set[tuple[str, str]]) -> dict[str, dict[str, Any]]:
    """Per instance: parameter values and start values of unconnected inputs that the master sets.

    ``connected`` holds the (instance, input) pairs fed by a connection; their
    start values come from the source, so giving one is an error.
    """
    values_of: dict[str, dict[str, Any]] = {}
    for name, inst in system.instances.items():
        model = models[name]
        values: dict[str, Any] = {}
        for pname, value in system.shared_parameters.items():
            v = model.variables.get(pname)
            if v is not None and v.causality == "parameter":
                check_value_type(v, value, f"parameters.{pname}")
                values[pname] = value
        for pname, value in inst.parameters.items():
            key = f"instances.{name}.parameters.{pname}"
            try:
                v = model.variable(pname)
            except FmuLoadError as e:
                raise ConfigError(key, str(e)) from None
            if v.causality != "parameter":
                raise ConfigError(key, f"{pname} is {_a(v.causality)}, not a parameter")
            check_value_type(v, value, key)
            values[pname] = value
        for iname, value in system.shared_inputs.items():
            v = model.variables.get(iname)
            if v is not None and v.causality == "input" and (name, iname) not in connected:
                values[iname] = value
        for iname, value in inst.inputs.items():
            key = f"instances.{name}.inputs.{iname}"
            check_variable(models, name, iname, "input", key)
            if (name, iname) in connected:
                raise ConfigError(key, f"{name}.{iname} is connected; its start value comes from the source")
            values[iname] = value
        values_of[name] = values
    for pname in system.shared_parameters:
        if not any(pname in vals for vals in values_of.values()):
            raise ConfigError(f"parameters.{pname}", "no instance has a parameter of that name")
    return values_of
