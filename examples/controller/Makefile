# Build the controller example against the emitted kernels (generated/c only).
CC ?= cc
CFLAGS = -std=c99 -pedantic -Wall -Wextra -Wconversion -Werror -O2
GEN = ../../generated/c

controller: main.c delta_controller.c delta_controller.h $(wildcard $(GEN)/*.c $(GEN)/*.h)
	$(CC) $(CFLAGS) -I$(GEN) main.c delta_controller.c $(GEN)/*.c -lm -o $@

clean:
	rm -f controller

.PHONY: clean
