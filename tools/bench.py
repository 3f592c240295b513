"""Run every package benchmark and print its figures (`make bench`).

Benchmarks live in ros2_ws/src/<pkg>/bench/bench_*.py; each prints one
figure per line as ``NAME: VALUE UNIT``.  This runner executes them one after
the other (they compete for two cores otherwise), forwards those lines, and
reports a benchmark that fails or prints nothing instead of hiding it.
"""
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FIGURE = re.compile(r'^[A-Za-z0-9_./-]+: \S+( \S+)*$')


def main() -> int:
    scripts = sorted((ROOT / 'ros2_ws' / 'src').glob('*/bench/bench_*.py'))
    only = sys.argv[1:]
    if only:
        scripts = [s for s in scripts if any(o in s.name for o in only)]
    failed = 0
    for script in scripts:
        t0 = time.monotonic()
        proc = subprocess.run([sys.executable, str(script)], cwd=ROOT, capture_output=True, text=True)
        figures = [ln for ln in proc.stdout.splitlines() if FIGURE.match(ln.strip())]
        for ln in figures:
            print(ln.strip(), flush=True)
        if proc.returncode != 0 or not figures:
            failed += 1
            print(f'bench_failed_{script.stem}: {proc.returncode} exit_code', flush=True)
            sys.stderr.write(proc.stderr[-2000:])
        print(f'bench_wall_{script.stem}: {time.monotonic() - t0:.1f} s', flush=True)
    return 1 if failed else 0


if __name__ == '__main__':
    sys.exit(main())
