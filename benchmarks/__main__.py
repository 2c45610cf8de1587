"""Run benchmarks: ``python -m benchmarks [NAME ...]`` (default: all).

Each module ``benchmarks/bench_*.py`` has a ``main()`` that prints its figures and
the ratio to its named baseline, measured in the same run on the same machine.
"""
import importlib
import pkgutil
import sys
import time

import benchmarks


def main(argv):
    names = sorted(m.name[len("bench_"):] for m in pkgutil.iter_modules(benchmarks.__path__)
                   if m.name.startswith("bench_"))
    wanted = argv or names
    unknown = [w for w in wanted if w not in names]
    if unknown:
        print(f"unknown benchmark(s) {unknown}; known: {names}", file=sys.stderr)
        return 2
    for name in wanted:
        print(f"\n=== benchmark: {name}")
        t0 = time.perf_counter()
        importlib.import_module(f"benchmarks.bench_{name}").main()
        print(f"(benchmark {name} took {time.perf_counter() - t0:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
