"""What a recipient of the FMUs runs, inside the mount namespace of test_recipient.py.

    python recipient_run.py SPEC.json

Runs under the recipient's Python (another CPython minor, a venv with only
fmpy, numpy, scipy) with the building machine's paths hidden, so it imports
nothing of the project: the spec (JSON) names the copied FMUs, the C host, the
output folder and the refusal cases. Writes into the output folder, for each FMU:
``<FMU>_crosscheck.csv`` (fmpy replaying its documentation/<FMU>_in.csv),
``<FMU>_fmpy.npy`` and ``<FMU>_host.csv`` (fmpy and the C host from the same
start values), and ``result.json``: what is hidden, the C host's exit status
and messages, and the refusal cases' exit status and messages.
"""

import json
import os
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.util import read_csv, write_csv


def _opt(text):
    return {k.strip(): float(v) for k, v in (line.split(",", 1) for line in text.splitlines() if "," in line)}


def _host_args(host, root, model, md, values, outputs, step, steps):
    by_name = {v.name: v for v in md.modelVariables}
    resources = root / "resources" if (root / "resources").is_dir() else root  # the native FMUs have none
    args = [host, str(root / "binaries/linux64" / f"{model}.so"), str(resources), md.guid, repr(step), str(steps)]
    for name, value in values.items():
        args += ["-i" if by_name[name].type == "Integer" else "-r", f"{by_name[name].valueReference}={value!r}"]
    for name in outputs:
        args += ["-o", str(by_name[name].valueReference)]
    return args


def hidden(paths):
    """For each hidden path: True if nothing is readable there any more."""
    out = {}
    for p in paths:
        if os.path.isdir(p):
            out[p] = not os.listdir(p)
        else:
            try:
                with open(p, "rb") as f:
                    out[p] = not f.read(4)
            except OSError:
                out[p] = True
    return out


def run_fmu(spec, model, out, work):
    fmu = str(Path(spec["fmus"]) / f"{model}.fmu")
    md = read_model_description(fmu)
    with zipfile.ZipFile(fmu) as zf:
        opt = _opt(zf.read(f"documentation/{model}_ref.opt").decode())
        (work / f"{model}_in.csv").write_bytes(zf.read(f"documentation/{model}_in.csv"))
        (work / f"{model}_ref.csv").write_bytes(zf.read(f"documentation/{model}_ref.csv"))
        names = list(read_csv(str(work / f"{model}_ref.csv")).dtype.names[1:])
        zf.extractall(work / model)
    replay = simulate_fmu(fmu, input=read_csv(str(work / f"{model}_in.csv")), start_time=opt["StartTime"],
                          stop_time=opt["StopTime"], output_interval=opt["StepSize"], output=names)
    write_csv(str(out / f"{model}_crosscheck.csv"), replay)

    values, step, steps = spec["start_values"][model], spec["step"], spec["steps"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    ref = simulate_fmu(fmu, start_values=values, stop_time=steps * step, output_interval=step, output=outputs)
    np.save(out / f"{model}_fmpy.npy", ref)  # not CSV: names such as der(y,2) hold commas
    proc = subprocess.run(_host_args(spec["host"], work / model, model, md, values, outputs, step, steps),
                          capture_output=True, text=True, timeout=300,
                          env={"PATH": spec["path"], "BOGIE_FMU_PYTHON": sys.executable})
    (out / f"{model}_host.csv").write_text(proc.stdout)
    return {"returncode": proc.returncode, "stderr": proc.stderr[-3000:], "outputs": outputs}


def run_native(spec, model, out, work):
    """The native ``model`` under fmpy (the same start values), and in the C host with an empty environment."""
    fmu = Path(spec["native"]) / f"{model}.fmu"
    if not fmu.is_file():
        return None
    md = read_model_description(str(fmu))
    root = work / f"native-{model}"
    with zipfile.ZipFile(fmu) as zf:
        zf.extractall(root)
    values, step, steps = spec["start_values"][model], spec["step"], spec["steps"]
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    res = simulate_fmu(str(fmu), start_values=values, stop_time=steps * step, output_interval=step, output=outputs)
    np.save(out / f"{model}_native_fmpy.npy", res)
    proc = subprocess.run(_host_args(spec["host"], root, model, md, values, outputs, step, steps),
                          capture_output=True, text=True, timeout=300, env={})
    (out / f"{model}_native_host.csv").write_text(proc.stdout)
    return {"returncode": proc.returncode, "stderr": proc.stderr[-3000:], "outputs": outputs}


def refusals(spec, work):
    """Each refusal case: its exit status and everything it wrote to stderr."""
    model = spec["refusal_fmu"]
    root = work / model
    md = read_model_description(str(root / "modelDescription.xml"))
    binary = str(root / "binaries/linux64" / f"{model}.so")
    out = {}
    for name, case in spec["refusals"].items():
        if case["host"] == "c":
            args = [spec["host"], binary, str(root / "resources"), md.guid, "0.005", "1"]
        else:  # the ctypes host, run by case["python"]
            args = [case["python"], spec["ctypes_host"], binary, str(root / "resources"), md.guid]
        proc = subprocess.run(args, capture_output=True, text=True, timeout=120, env=case["env"])
        out[name] = {"returncode": proc.returncode, "stderr": proc.stderr, "stdout": proc.stdout}
    return out


def main(spec_path):
    spec = json.loads(Path(spec_path).read_text())
    out = Path(spec["out"])
    result = {"python": "{}.{}.{}".format(*sys.version_info[:3]), "hidden": hidden(spec["hidden"]), "hosts": {},
              "native": {}}
    try:
        import ctypes

        ctypes.CDLL("libpython3.11.so.1.0")
        result["libpython311_loadable"] = True
    except OSError:
        result["libpython311_loadable"] = False
    with tempfile.TemporaryDirectory(prefix="recipient_") as tmp:
        work = Path(tmp)
        for model in spec["models"]:
            result["hosts"][model] = run_fmu(spec, model, out, work)
            result["native"][model] = run_native(spec, model, out, work)
        result["refusals"] = refusals(spec, work)
    (out / "result.json").write_text(json.dumps(result, indent=1))


def fmpy_refusal(fmu):
    """fmpy simulating ``fmu`` (in a namespace where a requirement is hidden): print what happens."""
    try:
        simulate_fmu(fmu, stop_time=0.01)
    except Exception as e:  # fmpy raises a bare Exception when fmi2Instantiate returns NULL
        print(f"EXCEPTION {type(e).__name__}: {e}")
        return 4
    return 0


if __name__ == "__main__":
    if sys.argv[1] == "--fmpy-refusal":
        sys.exit(fmpy_refusal(sys.argv[2]))
    main(sys.argv[1])
