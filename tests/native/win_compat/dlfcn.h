/*
 * The few POSIX calls of tests/fmu/c_host/host.c on Windows (mingw-w64), so that
 * the same host source builds as host.exe for the win64 native FMUs under wine.
 */
#ifndef BN_WIN_DLFCN_H
#define BN_WIN_DLFCN_H
#include <stdio.h>
#include <stdlib.h>
#include <windows.h>

#define RTLD_NOW 2
#define RTLD_LOCAL 0

static char bn_dl_error[512];

static void *dlopen(const char *path, int flags)
{
    (void)flags;
    HMODULE h = LoadLibraryA(path);
    if (!h) snprintf(bn_dl_error, sizeof bn_dl_error, "LoadLibrary(%s) failed: error %lu", path, GetLastError());
    return (void *)h;
}

static void *dlsym(void *lib, const char *name)
{
    FARPROC f = GetProcAddress((HMODULE)lib, name);
    if (!f) snprintf(bn_dl_error, sizeof bn_dl_error, "GetProcAddress(%s) failed", name);
    return (void *)(uintptr_t)f;
}

static int dlclose(void *lib) { return FreeLibrary((HMODULE)lib) ? 0 : -1; }
static char *dlerror(void) { return bn_dl_error; }
static char *realpath(const char *path, char *resolved) { return _fullpath(resolved, path, MAX_PATH); }
#endif
