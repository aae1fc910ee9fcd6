/* tests/fuzz/fuzz.h: the libFuzzer entry points a harness defines
 * (fuzz_<name>.c) and driver.c or libFuzzer calls. */
#ifndef HS_FUZZ_H
#define HS_FUZZ_H

#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
/* Optional: driver.c declares it weak. */
int LLVMFuzzerInitialize(int *argc, char ***argv);

#endif
