"""The project's speed yardstick: a plain single-threaded C loop of the exact contact DSMC.

    python benchmarks/yardstick.py [ALPHA MASS_RATIO INERTIA DENSITY COLLISIONS]

(defaults 0.5 1 1/12 1 1e7). ``benchmarks/yardstick/yardstick.c`` is the loop (thinning of the
turning needle's collision rate, docs/physics.md "DSMC of the homogeneous Boltzmann equation");
this driver compiles it with the system C compiler (``cc -O2``, ``$CC`` if set) into a cache
folder under the system's temporary directory, keyed by the source's hash and the flags, and runs
it. It prints the program's one line, ``gT=... gR=...  N Mcoll/s cand/coll=...``, where N is
million collisions per CPU second (the program times itself with clock(), so a loaded machine
slows it less than a wall clock would). The benchmarks quote their speeds as ratios to N measured
in the same run: ``rate(run())`` is the one reading of that line. Needs no installed package.
"""

from __future__ import annotations

import hashlib
import os
import re
import shlex
import subprocess
import sys
import tempfile
from fractions import Fraction
from pathlib import Path

#: The C source of the yardstick.
SOURCE = Path(__file__).resolve().parent / "yardstick" / "yardstick.c"
#: The compiler's optimisation flags.
FLAGS = ("-O2",)
#: The scene and collision count of a default run (alpha, m/M, I/(M L^2), n L^2, collisions).
DEFAULT = (0.5, 1.0, 1 / 12, 1.0, 10_000_000)


def build(source=SOURCE) -> Path:
    """Compile ``source`` (once per source text, compiler and flags) and return the program."""
    source = Path(source)
    cc = shlex.split(os.environ.get("CC", "cc"))
    key = hashlib.sha256(source.read_bytes() + repr((cc, FLAGS)).encode()).hexdigest()[:16]
    folder = Path(tempfile.gettempdir()) / f"needlebath-yardstick-{key}"
    program = folder / source.stem
    if not program.is_file():
        folder.mkdir(parents=True, exist_ok=True)
        partial = folder / f"{source.stem}.{os.getpid()}.tmp"
        subprocess.run([*cc, *FLAGS, "-o", str(partial), str(source), "-lm"], check=True)
        os.replace(partial, program)  # another process building it at the same time is harmless
    return program


def run(alpha=DEFAULT[0], mass_ratio=DEFAULT[1], inertia=DEFAULT[2], density=DEFAULT[3],
        collisions=DEFAULT[4], source=SOURCE) -> str:
    """Run the yardstick at a scene; returns its output line."""
    out = subprocess.run([str(build(source)), repr(float(alpha)), repr(float(mass_ratio)), repr(float(inertia)),
                          repr(float(density)), str(int(collisions))], capture_output=True, text=True, check=True)
    return out.stdout.strip()


def rate(output: str) -> float:
    """Collisions per CPU second read from the yardstick's output line."""
    m = re.search(r"([0-9.]+) Mcoll/s", output)
    if not m:
        raise RuntimeError(f"cannot read the yardstick's output: {output!r}")
    return float(m.group(1)) * 1e6


def gammas(output: str):
    """(gamma_T, gamma_R) read from the yardstick's output line, or None."""
    g = re.search(r"gT=([0-9.]+) gR=([0-9.]+)", output)
    return (float(g.group(1)), float(g.group(2))) if g else None


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if argv in (["-h"], ["--help"]) or len(argv) not in (0, 5):
        print(__doc__.strip().splitlines()[2].strip(), file=sys.stderr)
        return 0 if argv in (["-h"], ["--help"]) else 2
    args = [float(Fraction(a)) for a in argv[:4]] + [int(Fraction(argv[4]))] if argv else DEFAULT
    print(run(*args), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
