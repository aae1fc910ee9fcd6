/* cli/main.c: placeholder entry point until the verbs land. */
#include <stdio.h>
#include "builders/kdtree.h"
int main(void) { printf("hiersah %s\n", HS_VERSION); return 0; }
