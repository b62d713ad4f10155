/*
 * Loader of the bogie FMUs on Linux: lets a pythonfmu FMU run in a process without Python.
 *
 * Built by bogie_fmu_base/build.py as binaries/linux64/<model>.so, next to
 * pythonfmu's own binary renamed to its soname, libpythonfmu-export.so. This
 * library has no FMI code: it is linked against libpythonfmu-export.so (which
 * provides every fmi2 function, found by dlsym through the dependency) and
 * against the building interpreter's libpython (both with RUNPATH, so a host
 * needs no LD_LIBRARY_PATH). Its constructor runs when the host loads the FMU,
 * before any fmi2 call:
 *
 * 1. It makes libpython's symbols global. Hosts dlopen() FMUs with RTLD_LOCAL,
 *    which hides libpython from the extension modules (math, numpy, scipy) the
 *    interpreter loads later, and they fail with "undefined symbol: PyFloat_Type".
 * 2. If no interpreter runs yet (a C host), it starts one whose program name is
 *    the building interpreter (BOGIE_PYTHON_EXECUTABLE, e.g. a venv's
 *    bin/python): Python then finds its standard library and, through the
 *    venv's pyvenv.cfg, the site-packages with numpy and scipy, exactly as
 *    that python would. PYTHONHOME and PYTHONPATH in the host's environment
 *    still apply. Signal handlers are left to the host. pythonfmu sees the
 *    running interpreter and uses it; nobody finalises it (FMI does not ask
 *    for it, and finalising with numpy loaded is unsafe).
 *
 * In a Python host (fmpy, libcosimpy) the interpreter runs already and only
 * step 1 happens, which is then a no-op.
 */
#define _GNU_SOURCE
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <dlfcn.h>
#include <stdio.h>

#if !defined(BOGIE_PYTHON_EXECUTABLE) || !defined(BOGIE_LIBPYTHON)
#error "compile with -DBOGIE_PYTHON_EXECUTABLE=\"...\" -DBOGIE_LIBPYTHON=\"libpythonX.Y.so.1.0\""
#endif

__attribute__((constructor)) static void bogie_fmu_start_python(void)
{
    if (!dlopen(BOGIE_LIBPYTHON, RTLD_NOW | RTLD_GLOBAL | RTLD_NOLOAD)) {
        fprintf(stderr, "bogie FMU loader: cannot make %s global: %s\n", BOGIE_LIBPYTHON, dlerror());
        return;
    }
    if (Py_IsInitialized()) return;

    PyConfig config;
    PyConfig_InitPythonConfig(&config);
    config.install_signal_handlers = 0;
    PyStatus status = PyConfig_SetBytesString(&config, &config.program_name, BOGIE_PYTHON_EXECUTABLE);
    if (!PyStatus_Exception(status)) status = Py_InitializeFromConfig(&config);
    PyConfig_Clear(&config);
    if (PyStatus_Exception(status)) {
        fprintf(stderr, "bogie FMU loader: starting Python (%s) failed: %s\n", BOGIE_PYTHON_EXECUTABLE,
                status.err_msg ? status.err_msg : "unknown error");
        return;
    }
    PyEval_SaveThread(); /* release the GIL: pythonfmu takes it per call with PyGILState_Ensure */
}
