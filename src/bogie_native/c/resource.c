/*
 * Files named by parameters (track_file, ...): an absolute path is that file, a relative path a reference
 * into the FMU's own resources folder. The rule of bogie_core.resource_files.resolve; tested against it in
 * tests/native/test_resource_files.py.
 */
#ifndef _WIN32
#define _XOPEN_SOURCE 700 /* realpath, PATH_MAX under -std=c99 */
#else
#ifndef _WIN32_WINNT
#define _WIN32_WINNT 0x0600 /* GetFinalPathNameByHandleA */
#endif
#include <windows.h>
#endif
#include "resource.h"

#include <ctype.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static int hex(int ch)
{
    if (ch >= '0' && ch <= '9') return ch - '0';
    ch = tolower(ch);
    return ch >= 'a' && ch <= 'f' ? ch - 'a' + 10 : -1;
}

void bn_resource_dir(const char *location, char *dir, size_t len)
{
    size_t n = 0;
    dir[0] = '\0';
    if (!location || !location[0] || len < 2) return;
    const char *p = location;
    int uri = strncmp(p, "file:", 5) == 0;
    if (uri) {
        p += 5;
        if (strncmp(p, "//", 2) == 0) { /* file://host/path: only the local host */
            p += 2;
            if (strncmp(p, "localhost", 9) == 0) p += 9;
            if (*p != '/') return;
        }
#ifdef _WIN32
        if (p[0] == '/' && isalpha((unsigned char)p[1]) && p[2] == ':') p++; /* file:///C:/... */
#endif
    } else if (strstr(location, "://")) {
        return; /* a URI of another scheme */
    }
    for (; *p && n + 1 < len; p++) {
        int hi, lo;
        if (uri && p[0] == '%' && (hi = hex((unsigned char)p[1])) >= 0 && (lo = hex((unsigned char)p[2])) >= 0) {
            dir[n++] = (char)(hi * 16 + lo);
            p += 2;
        } else {
            dir[n++] = *p;
        }
    }
    while (n > 1 && (dir[n - 1] == '/' || dir[n - 1] == '\\')) n--;
    dir[n] = '\0';
}

static int absolute(const char *path)
{
#ifdef _WIN32
    if (path[0] == '\\' || (isalpha((unsigned char)path[0]) && path[1] == ':')) return 1;
#endif
    return path[0] == '/';
}

#ifdef _WIN32
/* 1 and the final path of ``path`` (links and junctions followed, as the file system resolves them) in ``out``;
   0 if it cannot be opened (a missing file is reported by its reader). */
static int final_path(const char *path, char *out, DWORD len)
{
    HANDLE h = CreateFileA(path, 0, FILE_SHARE_READ | FILE_SHARE_WRITE | FILE_SHARE_DELETE, NULL, OPEN_EXISTING,
                           FILE_FLAG_BACKUP_SEMANTICS, NULL); /* the flag opens a folder too */
    if (h == INVALID_HANDLE_VALUE) return 0;
    DWORD n = GetFinalPathNameByHandleA(h, out, len, FILE_NAME_NORMALIZED | VOLUME_NAME_DOS);
    CloseHandle(h);
    return n > 0 && n < len;
}
#endif

/* 1 if the '/'-separated path has a ".." segment */
static int climbs(const char *path)
{
    for (const char *p = path; *p;) {
        const char *end = strchr(p, '/');
        size_t n = end ? (size_t)(end - p) : strlen(p);
        if (n == 2 && p[0] == '.' && p[1] == '.') return 1;
        p += n + (end ? 1 : 0);
    }
    return 0;
}

int bn_resource_path(const char *dir, const char *name, const char *value, char *out, size_t len, char *msg,
                     size_t mlen)
{
    if (!value[0] || absolute(value)) {
        snprintf(out, len, "%s", value);
        return 0;
    }
    if (strchr(value, '\\') || strchr(value, ':') || climbs(value)) {
        snprintf(msg, mlen, "%s = '%s': expected an absolute path or a path relative to the FMU's resources "
                 "folder with no '..', '\\' or ':'", name, value);
        return -1;
    }
    if (!dir || !dir[0]) {
        snprintf(msg, mlen, "%s = '%s': expected an absolute path (a relative path is resolved against the FMU's "
                 "resources folder, and the host gave none)", name, value);
        return -1;
    }
    if ((size_t)snprintf(out, len, "%s/%s", dir, value) >= len) {
        snprintf(msg, mlen, "%s = '%s': the path in the resources folder is too long", name, value);
        return -1;
    }
    int outside = 0;
#ifndef _WIN32
    char root[PATH_MAX], real[PATH_MAX];
    if (realpath(dir, root) && realpath(out, real)) { /* a missing file is reported by its reader */
        size_t n = strlen(root);
        outside = strncmp(real, root, n) != 0 || (real[n] != '/' && !(n == 1 && root[0] == '/'));
    }
#else
    char root[2048], real[2048]; /* "\\?\C:\..." on both: the prefix is compared without regard to case */
    if (final_path(dir, root, sizeof root) && final_path(out, real, sizeof real)) {
        size_t n = strlen(root);
        while (n > 0 && root[n - 1] == '\\') n--; /* a drive's root ends in a separator */
        outside = _strnicmp(real, root, n) != 0 || real[n] != '\\';
    }
#endif
    if (outside) {
        snprintf(msg, mlen, "%s = '%s': expected a file inside the FMU's resources folder (this one leaves "
                 "it through a link)", name, value);
        return -1;
    }
    return 0;
}
