"""Benchmark ratios of several commits side by side, measured in one session.

For each commit given, a temporary git worktree is made under ``/tmp`` and that
commit's own ``bench_cubic.py --quick``, ``bench_trig.py --quick --timing-only`` and
``bench_online.py --quick`` run against that commit's ``src`` (``PYTHONPATH``), so
that each commit is timed with its own code against the same peers (scipy, LAPACK,
ruckig) in the same process. The ratios they print are collected and shown in one
table, one column per commit.

Kernels: a commit with ahead-of-time kernels (``src/splinetraj/_compiled.py`` with
``build_extension``) uses its extension ``splinetraj._aot``: copied from this
checkout's ``src/splinetraj`` when it was built from the same kernel sources, else built
in the worktree (``python setup.py build_ext --inplace``, a few minutes). An older
commit uses numba's JIT with its disk cache. Either way every benchmark first runs
once untimed (which compiles and caches the JIT kernels), then ``--repeat`` times,
the commits interleaved, so that a change of load hits them all alike; the table
gives the median over the repeats and, with ``--spread``, the range.

Run (from the repository root)::

    python benchmarks/compare_commits.py 21f44c0 95a094e HEAD [--repeat 3] [--all] \
        [--workdir /tmp/compare]

Ratios < 1 mean splinetraj is faster than the peer. ``--all`` also prints every row
that only some commits' benchmarks have (the benchmarks changed over time);
``--workdir`` keeps the worktrees (and their warm JIT caches) for the next run.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BENCHES = {
    "cubic": ["benchmarks/bench_cubic.py", "--quick"],
    "trig": ["benchmarks/bench_trig.py", "--quick", "--timing-only"],
    "online": ["benchmarks/bench_online.py", "--quick"],
}
NUM = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"

#: Rows that several generations of bench_online print under different labels:
#: (label in the table, patterns of the rows' labels as the scripts print them).
#: The old script times replace_via_point on random requests, the new one with `now`
#: inside the window; both against ruckig's calculate on the same problems.
ONLINE_ALIASES = [
    ("online: replace_via_point 7 joints m=4 trig / ruckig",
     [r"^replace_via_point 7 4 trig True$", r"^trig: replace_via_point \(convenient call\)$"]),
    ("online: replace_via_point 7 joints m=4 quintic / ruckig",
     [r"^replace_via_point 7 4 quintic True$",
      r"^quintic: replace_via_point \(convenient call\)$"]),
    ("online: request_replace trig m=4 / ruckig",
     [r"^trig equalize=True$", r"^trig: request_replace \(\d+ accepted\)$"]),
    ("online: request_replace quintic m=4 / ruckig",
     [r"^quintic equalize=True$", r"^quintic: request_replace \(\d+ accepted\)$"]),
    ("online: stream tick cubic / ruckig calculate", [r"^cubic$", r"^cubic \(\d+ ticks\)$"]),
    ("online: stream tick with windows / ruckig calculate",
     [r"^cubic \+ trig \+ quintic windows( \(\d+ ticks\))?$"]),
]


def parse_cubic(text: str) -> dict[str, float]:
    rows: dict[str, float] = {}
    for line in text.splitlines():
        if m := re.match(rf"^\s*(\d+)\s+(\d+)\s+{NUM}us\s+{NUM}us\s+({NUM})\s*$", line):
            rows[f"cubic: construction n={m[1]} {m[2]} joint(s) / scipy"] = float(m[3])
        elif m := re.match(
                rf"^\s*(\d+)\s+(derivative \d|pos\.\.jerk fused)\s+{NUM}\s+{NUM}\s+({NUM})", line):
            rows[f"cubic: evaluate {m[1]} joint(s) {m[2]} / PPoly"] = float(m[3])
        elif m := re.match(rf"^Trajectory\.state\(t\):.*ratio ({NUM})", line):
            rows["cubic: state(t) 7 joints / PPoly"] = float(m[1])
    return rows


def parse_trig(text: str) -> dict[str, float]:
    rows: dict[str, float] = {}
    section = ""
    for line in text.splitlines():
        if line.startswith(("Construction", "Banded", "Evaluation")):
            section = line
        if section.startswith("Construction") and (m := re.match(r"^\s*(\d+)\s", line)):
            ratios = re.findall(rf"({NUM})x", line)
            for kind, r in zip(("equal h", "near-equal h", "random h"), ratios, strict=False):
                rows[f"trig: construction n={m[1]} {kind} / cubic_spline"] = float(r)
        elif section.startswith("Banded") and (
                m := re.match(rf"^\s*(\d+)\s+{NUM}\s+{NUM}\s+({NUM})\s*$", line)):
            rows[f"trig: banded solve bw={m[1]} / LAPACK dpbsv"] = float(m[2])
        elif section.startswith("Evaluation") and line.startswith("ratio"):
            joints = re.search(r"\((\d+) joint", section)
            nj = joints[1] if joints else "?"
            for what, r in re.findall(rf"(position|evaluate_all\(3\)|state)\s+({NUM})x", line):
                rows[f"trig: trig4 {what} {nj} joint(s) / cubic"] = float(r)
    return rows


def parse_online(text: str) -> dict[str, float]:
    raw: dict[str, float] = {}
    med_from_end = None
    section = ""
    for line in text.splitlines():
        if line.startswith("# "):  # e.g. "# Replanner.replace, 7 joints (us; ...)"
            section = re.split(r"[,(]| latency", line[2:])[0].strip()
            continue
        if "med/r" in line:  # a table header: the median ratio is the second-to-last column
            med_from_end = 2
            continue
        if m := re.match(rf"^\s*(.*?):.*median/ruckig(?:-calculate)? ({NUM})\s*$", line):
            raw[m[1].strip()] = float(m[2])
            continue
        tokens = line.split()
        if med_from_end and len(tokens) > 4 and re.fullmatch(NUM, tokens[-1]):
            k = len(tokens)
            while k > 0 and re.fullmatch(NUM, tokens[k - 1]):
                k -= 1
            label = " ".join(tokens[:k])
            if label:
                raw[label if label[0].isalpha() else f"{section} {label}"] = float(
                    tokens[-med_from_end])
        elif not line.strip():
            med_from_end = None
    rows: dict[str, float] = {}
    for label, value in raw.items():
        for alias, patterns in ONLINE_ALIASES:
            if any(re.match(p, label) for p in patterns):
                rows[alias] = value
                break
        else:
            rows[f"online: {label} / ruckig"] = value
    return rows


PARSERS = {"cubic": parse_cubic, "trig": parse_trig, "online": parse_online}


def run(cmd: list[str], cwd: Path, env: dict[str, str] | None = None) -> str:
    proc = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, check=False)
    if proc.returncode:
        raise RuntimeError(f"{' '.join(cmd)} in {cwd} failed:\n{proc.stdout}\n{proc.stderr}")
    return proc.stdout


def prepare(commit: str, base: Path) -> tuple[str, Path, dict[str, str], str]:
    """A worktree of `commit` under `base`, its environment and how it gets kernels."""
    sha = run(["git", "rev-parse", "--short", commit], ROOT).strip()
    tree = base / sha
    if not tree.exists():  # else a worktree kept by --workdir (its JIT cache is warm)
        run(["git", "worktree", "add", "--detach", str(tree), sha], ROOT)
    env = dict(os.environ, PYTHONPATH=str(tree / "src"))
    env.pop("SPLINETRAJ_JIT", None)
    compiled = tree / "src" / "splinetraj" / "_compiled.py"
    if not compiled.exists() or "def build_extension" not in compiled.read_text():
        return sha, tree, env, "numba JIT (warm cache)"
    probe = [sys.executable, "-W", "ignore", "-c",
             "import splinetraj._compiled as c; print(c.aot_module() is not None)"]
    for so in (ROOT / "src" / "splinetraj").glob("_aot*.so"):
        shutil.copy2(so, tree / "src" / "splinetraj" / so.name)
    if run(probe, tree, env).strip() == "True":
        return sha, tree, env, "AOT (extension of this checkout, same sources)"
    for so in (tree / "src" / "splinetraj").glob("_aot*.so"):
        so.unlink()
    print(f"{sha}: building its ahead-of-time kernels (a few minutes)...", flush=True)
    run([sys.executable, "setup.py", "build_ext", "--inplace"], tree, env)
    if run(probe, tree, env).strip() != "True":
        raise RuntimeError(f"{sha}: the built extension is not used")
    return sha, tree, env, "AOT (built in the worktree)"


def table(columns: list[str], results: dict[str, dict[str, list[float]]], show_all: bool,
          spread: bool) -> None:
    labels: list[str] = []
    for col in columns:
        labels += [k for k in results[col] if k not in labels]
    if not show_all:
        labels = [k for k in labels if all(k in results[c] for c in columns)]
    width = max(len(k) for k in labels)
    cell = 17 if spread else 9
    print(f"{'ratio (median of repeats)':<{width}} " + " ".join(f"{c:>{cell}}" for c in columns))
    for label in labels:
        cells = []
        for col in columns:
            values = results[col].get(label)
            if not values:
                cells.append(f"{'-':>{cell}}")
            elif spread:
                med = f"{statistics.median(values):.3g}"
                cells.append(f"{med} [{min(values):.3g}-{max(values):.3g}]".rjust(cell))
            else:
                cells.append(f"{statistics.median(values):>{cell}.3g}")
        print(f"{label:<{width}} " + " ".join(cells))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("commits", nargs="+", help="commits to compare, oldest first")
    ap.add_argument("--repeat", type=int, default=2, help="timed runs per benchmark (2)")
    ap.add_argument("--only", choices=sorted(BENCHES), action="append",
                    help="run only this benchmark (may be given more than once)")
    ap.add_argument("--all", action="store_true", help="also rows not every commit prints")
    ap.add_argument("--spread", action="store_true", help="show min-max of the repeats")
    ap.add_argument("--workdir", type=Path,
                    help="make (or reuse) the worktrees in this folder and keep them")
    args = ap.parse_args()
    if args.repeat < 1:
        ap.error(f"--repeat must be at least 1, got {args.repeat}")
    benches = args.only or list(BENCHES)
    base = args.workdir or Path(tempfile.mkdtemp(prefix="splinetraj-compare-"))
    base.mkdir(parents=True, exist_ok=True)
    trees = []
    try:
        for commit in args.commits:
            trees.append(prepare(commit, base))
            print(f"{trees[-1][0]}: {trees[-1][3]}", flush=True)
        for _sha, tree, env, _ in trees:  # untimed: compiles and caches JIT kernels
            for name in benches:
                run([sys.executable, *BENCHES[name]], tree, env)
        results: dict[str, dict[str, list[float]]] = {sha: {} for sha, *_ in trees}
        for rep in range(args.repeat):
            for sha, tree, env, _ in trees:
                for name in benches:
                    rows = PARSERS[name](run([sys.executable, *BENCHES[name]], tree, env))
                    for label, value in rows.items():
                        results[sha].setdefault(label, []).append(value)
            print(f"repeat {rep + 1}/{args.repeat} done", flush=True)
        print()
        table([sha for sha, *_ in trees], results, args.all, args.spread)
    finally:
        if args.workdir:
            print(f"worktrees kept in {base} (remove with git worktree remove)")
        else:
            for _, tree, _, _ in trees:
                run(["git", "worktree", "remove", "--force", str(tree)], ROOT)
            shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
