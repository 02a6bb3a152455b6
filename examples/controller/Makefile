# Build the controller example against the emitted kernels (generated/c only).
CC ?= cc
CFLAGS = -std=c99 -pedantic -Wall -Wextra -Wconversion -Werror -O2
GEN = ../../generated/c

# The example uses the lumped model only: delta_model.c and its headers.
controller: main.c delta_controller.c delta_controller.h $(GEN)/delta_model.c $(GEN)/delta_model.h $(GEN)/delta_common.h
	$(CC) $(CFLAGS) -I$(GEN) main.c delta_controller.c $(GEN)/delta_model.c -lm -o $@

clean:
	rm -f controller

.PHONY: clean
