"""Can this Python run the FMU? Shipped in each FMU as ``resources/bogie_fmu_probe.py``.

The FMU's loader (``status_shim.c``) runs it as ``PYTHON bogie_fmu_probe.py
REQUIREMENTS`` for a candidate interpreter, or calls :func:`probe` inside an
interpreter that already runs; ``bogie-cosim fmu-check`` runs it too. It prints
``key=value`` lines:

* ``version=3.12.1`` (always first), ``executable=`` (``sys.executable``),
* ``libpython=`` the interpreter's shared libpython, empty if it has none,
* ``missing=numpy>=1.26 (not installed)``: one line per unmet requirement.

It must run (and report its version) on any Python 3, so it uses no newer syntax.
"""

import os
import re
import sys
import sysconfig

#: Oldest CPython the FMUs run on (pythonfmu 0.7, our slaves).
MIN_VERSION = (3, 10)
_REQUIREMENT = re.compile(r"^\s*([A-Za-z0-9_.\-]+)\s*(?:>=\s*([0-9][0-9A-Za-z.]*))?")


def libpython() -> str:
    """Path of this interpreter's shared libpython, or '' if it has none."""
    cv = sysconfig.get_config_var
    libdir = cv("LIBDIR") or ""
    names = [n for n in (cv("INSTSONAME"), cv("LDLIBRARY")) if n and ".so" in n]
    for d in (libdir, os.path.join(libdir, cv("MULTIARCH") or "")):
        for name in names:
            path = os.path.join(d, name)
            if d and os.path.isfile(path):
                return path
    return ""


def _numbers(version: str) -> tuple:
    out = []
    for part in version.split("."):
        digits = re.match(r"\d*", part).group()
        if not digits:
            break
        out.append(int(digits))
    return tuple(out)


def requirements(path: str) -> list:
    """(name, lower bound or '') per line of a requirements.txt (comments and blanks skipped)."""
    out = []
    with open(path) as f:
        for line in f:
            line = line.split("#", 1)[0].strip()
            m = _REQUIREMENT.match(line)
            if m:
                out.append((m.group(1), m.group(2) or ""))
    return out


def unmet(path: str) -> list:
    """'numpy>=1.26 (not installed)'-style text per requirement of ``path`` this Python does not meet."""
    import importlib

    problems = []
    for name, low in requirements(path):
        spec = name + (">=" + low if low else "")
        try:
            module = importlib.import_module(name.lower().replace("-", "_"))
        except Exception as e:  # any failure to import counts, e.g. a broken build
            problems.append("{} ({})".format(spec, "not installed" if isinstance(e, ImportError) and
                                         getattr(e, "name", None) == name else f"{type(e).__name__}: {e}"))
            continue
        if getattr(module, "__file__", None) is None:  # an empty folder of that name: a namespace package
            problems.append(f"{spec} (not installed)")
            continue
        have = str(getattr(module, "__version__", ""))
        if low and _numbers(have) < _numbers(low):
            problems.append("{} (found {})".format(spec, have or "no version"))
    return problems


def probe(path: str) -> str:
    """The report (``key=value`` lines) for this interpreter and the requirements file ``path``."""
    lines = ["version={}.{}.{}".format(*sys.version_info[:3]), "executable=" + (sys.executable or ""),
             "libpython=" + libpython()]
    if sys.version_info[:2] >= MIN_VERSION:
        lines += ["missing=" + p for p in unmet(path)]
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.stdout.write("version={}.{}.{}\n".format(*sys.version_info[:3]))
    sys.stdout.flush()
    sys.stdout.write(probe(sys.argv[1]).split("\n", 1)[1])
