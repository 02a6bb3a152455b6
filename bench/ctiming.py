"""Running the C harness and reducing its records to medians, spreads and ratios."""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .build import run

# Largest accepted max|diff| / max|emitted| per contender (the paper's method
# differentiates numerically: first differences are good to ~1e-8, second to ~1e-6;
# the single-precision kernels get a loose bound, their error is measured in tests).
AGREEMENT = {"handwritten": 1e-9, "sympy": 1e-9, "paper": 1e-5, "batch": 1e-12,
             "unvalidated": 1e-12, "float": 1e-2}


@dataclass(frozen=True)
class Spread:
    """Median and interquartile range of repeated measurements."""

    median: float
    q1: float
    q3: float

    @classmethod
    def of(cls, values) -> "Spread":
        v = np.asarray(values, dtype=float)
        q1, med, q3 = np.percentile(v, [25, 50, 75])
        return cls(float(med), float(q1), float(q3))

    def fmt(self, digits: int = 1) -> str:
        return f"{self.median:.{digits}f} [{self.q1:.{digits}f}–{self.q3:.{digits}f}]"


@dataclass
class CTimings:
    """ns per call by (kernel, contender) over the repetitions, and the agreement records."""

    states: int = 0
    reps: int = 0
    ns: dict[tuple[str, str], list[float]] = field(default_factory=lambda: defaultdict(list))
    latency: dict[tuple[str, str], list[float]] = field(
        default_factory=lambda: defaultdict(list))
    agreement: dict[tuple[str, str], tuple[float, int, int]] = field(default_factory=dict)

    def kernels(self) -> list[str]:
        return list(dict.fromkeys(k for k, _ in self.ns))

    def _table(self, latency: bool):
        return self.latency if latency else self.ns

    def spread(self, kernel: str, contender: str, latency: bool = False) -> Spread | None:
        values = self._table(latency).get((kernel, contender))
        return Spread.of(values) if values else None

    def ratio(self, kernel: str, contender: str, base: str, latency: bool = False
              ) -> Spread | None:
        """time(contender) / time(base), per repetition (the pair ran chunk by chunk)."""
        table = self._table(latency)
        a, b = table.get((kernel, contender)), table.get((kernel, base))
        if not a or not b:
            return None
        return Spread.of(np.asarray(a) / np.asarray(b))


def parse(text: str) -> CTimings:
    out = CTimings()
    for line in text.splitlines():
        rec = line.split()
        if not rec:
            continue
        if rec[0] == "meta":
            out.states, out.reps = int(rec[1]), int(rec[2])
        elif rec[0] == "agree":
            out.agreement[(rec[1], rec[2])] = (float(rec[3]), int(rec[4]), int(rec[5]))
        elif rec[0] in ("time", "latency"):
            out._table(rec[0] == "latency")[(rec[1], rec[2])].append(float(rec[4]))
    return out


def check_agreement(t: CTimings) -> list[str]:
    """Problems with the contenders' agreement with the emitted kernels (empty: all agree)."""
    problems = []
    for (kernel, contender), (err, mismatch, not_ok) in sorted(t.agreement.items()):
        if contender == "emitted":
            if not_ok:
                problems.append(f"{kernel}: emitted kernel fails on {not_ok} states")
            continue
        limit = AGREEMENT[contender]
        if mismatch or not err <= limit:
            problems.append(f"{kernel}/{contender}: max relative difference {err:.2e} "
                            f"(limit {limit:.0e}), {mismatch} status mismatches")
    return problems


def run_harness(exe: Path, states_file: Path, reps: int, kernels: list[str] | None = None
                ) -> CTimings:
    cmd = [str(exe), str(states_file), str(reps)]
    if kernels:
        cmd.append(",".join(kernels))
    result = parse(run(cmd).stdout)
    problems = check_agreement(result)
    if problems:
        raise AssertionError("contenders disagree with the emitted kernels:\n  "
                             + "\n  ".join(problems))
    return result
