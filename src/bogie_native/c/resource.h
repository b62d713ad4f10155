/* Files named by parameters, found in the FMU's resources folder (resource.c): the C twin of
   bogie_core.resource_files.resolve. */
#ifndef BN_RESOURCE_H
#define BN_RESOURCE_H

#include <stddef.h>

/* The folder of an fmuResourceLocation (FMI 2.0: a file: URI; FMI 3.0: a path) into dir, without a trailing
   separator; dir is "" for NULL, an empty location or a URI of another scheme. */
void bn_resource_dir(const char *location, char *dir, size_t len);
/* The file a unit reads for the value of the file parameter name: "" stays "", an absolute path is that file,
   a relative one is a resource reference joined to dir. Returns 0, or -1 with msg (naming the parameter and
   value) for a reference with '..', '\\' or ':', one that leaves dir through a link, or without a dir. */
int bn_resource_path(const char *dir, const char *name, const char *value, char *out, size_t len, char *msg,
                     size_t mlen);

#endif
