"""A Python FMI host with nothing but ctypes: instantiate an extracted FMU and free it.

    python ctypes_host.py BINARY.so RESOURCES_DIR GUID

For a Python host without fmpy or numpy, on any Python 3 (also ones the FMUs
refuse). Prints each logged message as ``[instance] category (status N): text``
on stderr, like host.c. Exit status: 0 instantiated, 4 fmi2Instantiate returned NULL.
"""

import ctypes
import os
import sys

LOGGER = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p)
ALLOCATE = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.c_size_t, ctypes.c_size_t)
FREE = ctypes.CFUNCTYPE(None, ctypes.c_void_p)


class Callbacks(ctypes.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOCATE), ("freeMemory", FREE),
                ("stepFinished", ctypes.c_void_p), ("componentEnvironment", ctypes.c_void_p)]


def main(binary, resources, guid):
    libc = ctypes.CDLL(None)
    libc.calloc.restype = ctypes.c_void_p
    libc.calloc.argtypes = [ctypes.c_size_t, ctypes.c_size_t]
    libc.free.argtypes = [ctypes.c_void_p]

    def log(env, instance, status, category, message):  # the message is a printf format; shown as is
        sys.stderr.write(f"[{instance.decode()}] {category.decode()} (status {status}): {message.decode()}\n")

    callbacks = Callbacks(LOGGER(log), ALLOCATE(lambda n, size: libc.calloc(n, size)),
                          FREE(lambda p: libc.free(p)), None, None)
    lib = ctypes.CDLL(binary)
    lib.fmi2Instantiate.restype = ctypes.c_void_p
    lib.fmi2Instantiate.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p,
                                    ctypes.POINTER(Callbacks), ctypes.c_int, ctypes.c_int]
    lib.fmi2FreeInstance.argtypes = [ctypes.c_void_p]
    uri = "file://" + os.path.abspath(resources)
    c = lib.fmi2Instantiate(b"host", 1, guid.encode(), uri.encode(), ctypes.byref(callbacks), 0, 0)
    if not c:
        sys.stderr.write("host: fmi2Instantiate failed\n")
        return 4
    lib.fmi2FreeInstance(c)
    return 0


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:4]))
