"""Status codes shared by every backend (the public C contract): NumPy only needs
these, so the installed runtime imports them without SymPy."""

OK, UNREACHABLE, SINGULAR, BAD_INPUT = 0, 1, 2, 3
STATUS_NAMES = {OK: "DELTA_OK", UNREACHABLE: "DELTA_UNREACHABLE",
                SINGULAR: "DELTA_SINGULAR", BAD_INPUT: "DELTA_BAD_INPUT"}
