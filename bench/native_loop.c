/*
 * Cost of one native doStep: loads a native FMU binary (dlopen), initialises it
 * and times N fmi2DoStep calls, then N macro steps (fmi2SetReal of the inputs,
 * fmi2DoStep, fmi2GetReal of the outputs), away from flange contact.
 *
 *   native_loop BINARY.so GUID N [-r VR=VALUE]... [-in VR]... [-out VR]...
 *
 * Prints "doStep_us=<x> macro_us=<y>" in CPU time of this process (CLOCK_PROCESS_CPUTIME_ID: on a
 * shared machine the wall clock counts the other processes' time too). Built and run by bench/bench_native.py.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment e, fmi2String i, fmi2Status s, fmi2String c, fmi2String m, ...)
{
    (void)e; (void)c;
    fprintf(stderr, "[%s] status %d: %s\n", i, (int)s, m);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    fmi2ValueReference rvr[64], ivr[64], ovr[64];
    double rval[64], ival[64], out[64];
    size_t nr = 0, ni = 0, no = 0;
    if (argc < 4) return 2;
    long n = strtol(argv[3], NULL, 10);
    for (int i = 4; i + 1 < argc; i += 2) {
        unsigned vr = (unsigned)strtoul(argv[i + 1], NULL, 10);
        if (!strcmp(argv[i], "-r")) {
            char *eq = strchr(argv[i + 1], '=');
            if (!eq || nr >= 64) return 2;
            rvr[nr] = vr;
            rval[nr++] = strtod(eq + 1, NULL);
        } else if (!strcmp(argv[i], "-in") && ni < 64) {
            ivr[ni] = vr;
            ival[ni++] = 0.0;
        } else if (!strcmp(argv[i], "-out") && no < 64) {
            ovr[no++] = vr;
        } else {
            return 2;
        }
    }
    void *lib = dlopen(argv[1], RTLD_NOW);
    if (!lib) { fprintf(stderr, "%s\n", dlerror()); return 3; }
    fmi2InstantiateTYPE *inst = (fmi2InstantiateTYPE *)dlsym(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)dlsym(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)dlsym(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_ = (fmi2ExitInitializationModeTYPE *)dlsym(lib, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE *setReal = (fmi2SetRealTYPE *)dlsym(lib, "fmi2SetReal");
    fmi2GetRealTYPE *getReal = (fmi2GetRealTYPE *)dlsym(lib, "fmi2GetReal");
    fmi2DoStepTYPE *doStep = (fmi2DoStepTYPE *)dlsym(lib, "fmi2DoStep");
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = inst("loop", fmi2CoSimulation, argv[2], "file:///tmp", &cb, fmi2False, fmi2False);
    if (!c || setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) || (nr && setReal(c, rvr, nr, rval)) || enter(c) ||
        exit_(c))
        return 4;
    const double h = 0.005;
    double t = 0.0, t0 = now();
    for (long k = 0; k < n; k++, t += h)
        if (doStep(c, t, h, fmi2True) != fmi2OK) return 5;
    double step_us = (now() - t0) / n * 1e6;
    t0 = now();
    for (long k = 0; k < n; k++, t += h) {
        ival[0] = 1e-4 * (double)(k % 7);
        if (setReal(c, ivr, ni, ival) || doStep(c, t, h, fmi2True) != fmi2OK || getReal(c, ovr, no, out)) return 5;
    }
    double macro_us = (now() - t0) / n * 1e6;
    printf("doStep_us=%.3f macro_us=%.3f\n", step_us, macro_us);
    return 0;
}
