#include "commands.h"
#include <stdio.h>
int sf_cmd_sweep(int argc, char **argv) { (void)argc; (void)argv; fprintf(stderr, "not yet\n"); return 2; }
