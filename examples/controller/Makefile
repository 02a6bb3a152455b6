# Build the controller examples against the emitted kernels (generated/c only).
CC ?= cc
AR ?= ar
CFLAGS = -std=c99 -pedantic -Wall -Wextra -Wconversion -Werror -O2
GEN = ../../generated/c
LOOP = delta_loop.c delta_online.c delta_jerk.c
LOOP_H = delta_loop.h delta_jerk.h delta_real.h

all: controller libdelta_loop.a libdeltaf_loop.a

# The replay example uses the lumped model only: delta_model.c and its headers.
controller: main.c delta_controller.c delta_controller.h $(GEN)/delta_model.c $(GEN)/delta_model.h $(GEN)/delta_common.h
	$(CC) $(CFLAGS) -I$(GEN) main.c delta_controller.c $(GEN)/delta_model.c -lm -o $@

# The real-loop controller (delta_loop.h) with the double kernels ...
libdelta_loop.a: $(LOOP) $(LOOP_H) $(GEN)/delta_model.c $(GEN)/delta_model.h
	$(CC) $(CFLAGS) -I$(GEN) -c delta_loop.c -o delta_loop.o
	$(CC) $(CFLAGS) -I$(GEN) -c delta_online.c -o delta_online.o
	$(CC) $(CFLAGS) -I$(GEN) -c delta_jerk.c -o delta_jerk.o
	$(CC) $(CFLAGS) -I$(GEN) -c $(GEN)/delta_model.c -o delta_model.o
	$(AR) rcs $@ delta_loop.o delta_online.o delta_jerk.o delta_model.o

# ... and in float on the deltaf_ kernels (-DDL_FLOAT), for a single-precision FPU.
libdeltaf_loop.a: $(LOOP) $(LOOP_H) $(GEN)/deltaf_model.c $(GEN)/deltaf_model.h
	$(CC) $(CFLAGS) -Wdouble-promotion -DDL_FLOAT -I$(GEN) -c delta_loop.c -o deltaf_loop.o
	$(CC) $(CFLAGS) -Wdouble-promotion -DDL_FLOAT -I$(GEN) -c delta_online.c -o deltaf_online.o
	$(CC) $(CFLAGS) -Wdouble-promotion -DDL_FLOAT -I$(GEN) -c delta_jerk.c -o deltaf_jerk.o
	$(CC) $(CFLAGS) -I$(GEN) -c $(GEN)/deltaf_model.c -o deltaf_model.o
	$(AR) rcs $@ deltaf_loop.o deltaf_online.o deltaf_jerk.o deltaf_model.o

clean:
	rm -f controller *.o *.a

.PHONY: all clean
