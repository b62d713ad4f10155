/*
 * A plain FMI 2.0 co-simulation host: no Python, no FMI library, only dlopen.
 *
 *   host BINARY.so RESOURCES_DIR GUID STEP N [-r VR=VALUE]... [-i VR=VALUE]... [-s VR=TEXT]... [-o VR]... [-F]
 *
 * Loads the FMU binary, instantiates it with the resources directory, sets the
 * Real (-r), Integer (-i) and String (-s) start values, initialises, takes N steps of STEP
 * seconds and prints time and the Real outputs (-o) after initialisation and
 * after every step as CSV (%.17g) on stdout. Terminates and frees the instance
 * and unloads the library. With -F it first finalises the Python interpreter the FMU started
 * (PyGILState_Ensure, Py_FinalizeEx, found with dlsym), as a host does that terminates its FMUs from
 * static destructors, and prints the status of fmi2Terminate on stderr ("terminate status N").
 * Exit status: 0 ok, 2 usage, 3 load, 4 FMI error.
 *
 * Compiled by tests/fmu/test_c_host.py against the FMI 2.0 headers that fmpy
 * ships (fmpy/c-code): cc -std=c99 host.c -ldl.
 */
#define _XOPEN_SOURCE 700
#include <dlfcn.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "host_common.h"

#define MAX_VARS 256

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)env;
    fprintf(stderr, "[%s] %s (status %d): ", instance ? instance : "?", category ? category : "", (int)status);
    va_start(args, message);
    vfprintf(stderr, message, args);
    va_end(args);
    fputc('\n', stderr);
}

/* Finalise the interpreter running in the process (exit 3 if there is none; -F is Linux only). */
static void finalise_python(void)
{
#ifdef RTLD_DEFAULT
    int (*ensure)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "PyGILState_Ensure");
    int (*finalize)(void) = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_FinalizeEx");
#else
    int (*ensure)(void) = NULL, (*finalize)(void) = NULL;
#endif
    if (!ensure || !finalize) {
        fprintf(stderr, "host: no Python interpreter in the process to finalise\n");
        exit(3);
    }
    ensure();
    fprintf(stderr, "host: Py_FinalizeEx returned %d\n", finalize());
}

#define CHECK(call)                                                             \
    do {                                                                        \
        fmi2Status s_ = (call);                                                 \
        if (s_ > fmi2Warning) {                                                 \
            fprintf(stderr, "host: %s returned status %d\n", #call, (int)s_);   \
            return 4;                                                           \
        }                                                                       \
    } while (0)

int main(int argc, char **argv)
{
    fmi2ValueReference rvr[MAX_VARS], ivr[MAX_VARS], ovr[MAX_VARS];
    fmi2Real rval[MAX_VARS], out[MAX_VARS];
    fmi2Integer ival[MAX_VARS];
    fmi2ValueReference svr[MAX_VARS];
    fmi2String sval[MAX_VARS];
    size_t nr = 0, ni = 0, ns = 0, no = 0;
    char uri[PATH_MAX + 16], resources[PATH_MAX];
    int i, finalise = 0;

    if (argc < 6) {
        fprintf(stderr, "usage: host BINARY.so RESOURCES_DIR GUID STEP N [-r VR=VALUE]... [-i VR=VALUE]... [-s VR=TEXT]... "
                        "[-o VR]...\n");
        return 2;
    }
    double h = strtod(argv[4], NULL);
    long steps = strtol(argv[5], NULL, 10);
    for (i = 6; i < argc; i++) {
        unsigned vr;
        double value;
        if (!strcmp(argv[i], "-F")) {
            finalise = 1;
            continue;
        }
        if (i + 1 >= argc || (nr >= MAX_VARS || ni >= MAX_VARS || ns >= MAX_VARS || no >= MAX_VARS)) {
            fprintf(stderr, "host: bad argument %s\n", argv[i]);
            return 2;
        }
        if (!strcmp(argv[i], "-r") && parse_pair(argv[i + 1], &vr, &value)) {
            rvr[nr] = vr;
            rval[nr++] = value;
        } else if (!strcmp(argv[i], "-i") && parse_pair(argv[i + 1], &vr, &value)) {
            ivr[ni] = vr;
            ival[ni++] = (fmi2Integer)value;
        } else if (!strcmp(argv[i], "-s") && strchr(argv[i + 1], '=')) {
            svr[ns] = (fmi2ValueReference)strtoul(argv[i + 1], NULL, 10);
            sval[ns++] = strchr(argv[i + 1], '=') + 1;
        } else if (!strcmp(argv[i], "-o")) {
            ovr[no++] = (fmi2ValueReference)strtoul(argv[i + 1], NULL, 10);
        } else {
            fprintf(stderr, "host: bad argument %s %s\n", argv[i], argv[i + 1]);
            return 2;
        }
        i++;
    }
    if (!realpath(argv[2], resources)) {
        perror("host: resources directory");
        return 2;
    }
#ifdef _WIN32
    for (char *p = resources; *p; p++)
        if (*p == '\\') *p = '/';
    snprintf(uri, sizeof uri, "file:///%s", resources); /* file:///C:/... */
#else
    snprintf(uri, sizeof uri, "file://%s", resources);
#endif

    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "host: dlopen failed: %s\n", dlerror());
        return 3;
    }
    fmi2GetVersionTYPE *getVersion = (fmi2GetVersionTYPE *)symbol(lib, "fmi2GetVersion");
    fmi2GetTypesPlatformTYPE *getTypesPlatform = (fmi2GetTypesPlatformTYPE *)symbol(lib, "fmi2GetTypesPlatform");
    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)symbol(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)symbol(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enterInit =
        (fmi2EnterInitializationModeTYPE *)symbol(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exitInit =
        (fmi2ExitInitializationModeTYPE *)symbol(lib, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE *setReal = (fmi2SetRealTYPE *)symbol(lib, "fmi2SetReal");
    fmi2SetIntegerTYPE *setInteger = (fmi2SetIntegerTYPE *)symbol(lib, "fmi2SetInteger");
    fmi2SetStringTYPE *setString = (fmi2SetStringTYPE *)symbol(lib, "fmi2SetString");
    fmi2GetRealTYPE *getReal = (fmi2GetRealTYPE *)symbol(lib, "fmi2GetReal");
    fmi2DoStepTYPE *doStep = (fmi2DoStepTYPE *)symbol(lib, "fmi2DoStep");
    fmi2TerminateTYPE *terminate = (fmi2TerminateTYPE *)symbol(lib, "fmi2Terminate");
    fmi2FreeInstanceTYPE *freeInstance = (fmi2FreeInstanceTYPE *)symbol(lib, "fmi2FreeInstance");

    if (strcmp(getVersion(), fmi2Version) || strcmp(getTypesPlatform(), fmi2TypesPlatform)) {
        fprintf(stderr, "host: FMI version %s, platform %s not supported\n", getVersion(), getTypesPlatform());
        return 3;
    }
    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    fmi2Boolean log = getenv("FMI_HOST_LOG") != NULL;
    fmi2Component c = instantiate("host", fmi2CoSimulation, argv[3], uri, &callbacks, fmi2False, log);
    if (!c) {
        fprintf(stderr, "host: fmi2Instantiate failed\n");
        return 4;
    }
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
    if (nr) CHECK(setReal(c, rvr, nr, rval));
    if (ni) CHECK(setInteger(c, ivr, ni, ival));
    if (ns) CHECK(setString(c, svr, ns, sval));
    CHECK(enterInit(c));
    CHECK(exitInit(c));

    printf("time");
    for (size_t k = 0; k < no; k++) printf(",%u", ovr[k]);
    printf("\n");
    for (long n = 0; n <= steps; n++) {
        double t = n * h;
        if (n > 0) CHECK(doStep(c, (n - 1) * h, h, fmi2True));
        if (no) CHECK(getReal(c, ovr, no, out));
        printf("%.17g", t);
        for (size_t k = 0; k < no; k++) printf(",%.17g", out[k]);
        printf("\n");
    }
    if (finalise) finalise_python();
    fmi2Status terminated = terminate(c);
    if (finalise) fprintf(stderr, "terminate status %d\n", (int)terminated);
    CHECK(terminated);
    freeInstance(c);
    fflush(stdout);
    if (dlclose(lib)) {
        fprintf(stderr, "host: dlclose failed: %s\n", dlerror());
        return 3;
    }
    return 0;
}
