/* code_pages.h — mapping this library's code into the process ahead of use
 * (code_pages.c). */
#ifndef RTRT_CODE_PAGES_H
#define RTRT_CODE_PAGES_H

/* Reads one byte of every 4 KiB page of share `part` of `parts` of the
 * read-only segments (code, constants) of the object this file is linked
 * into, so that the process's page tables map them. Idempotent and
 * harmless; returns the pages read (0 where the object cannot be found). */
int code_pages_touch(int part, int parts);

#endif
