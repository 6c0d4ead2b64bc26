"""The measured tables of the docs pages, printed from the committed raw files under ``results/`` (no run, no solve).

Not a test: a script with one function per table; each reads its raw file(s) and returns the markdown block
(a line naming the command, machine, date and commit of the measurement, then the table) that the docs page
holds verbatim between ``<!-- table: NAME -->`` and ``<!-- /table -->``; ``tests/test_results_tables.py``
re-makes every block from the committed files and fails on any difference::

    python benchmarks/results_tables.py startup        # docs/results-engine.md, from results/bench_startup.txt
    python benchmarks/results_tables.py rcomm          # docs/results-engine.md, from results/sweep_paper_rcomm/
    python benchmarks/results_tables.py engine_ab      # docs/results-engine.md, from results/bench_engine_ab_s7.txt
    python benchmarks/results_tables.py planner        # docs/results-engine.md, from results/bench_planner.txt
    python benchmarks/results_tables.py scale          # docs/results-engine.md, from results/bench_scale.txt
    python benchmarks/results_tables.py transport      # docs/transport.md, from results/bench_transport/
    python benchmarks/results_tables.py entropic       # docs/transport.md, from results/transport/bench_entropic.txt
    python benchmarks/results_tables.py dotmark        # docs/transport-families.md, results/transport/dotmark_real*.txt
    python benchmarks/results_tables.py dotmark128     # docs/transport-families.md, results/transport/dotmark_real_128.txt
    python benchmarks/results_tables.py --write        # rewrite every block of the pages from the raw files
"""

from __future__ import annotations

import argparse
import math
import re
from decimal import ROUND_HALF_UP, Decimal
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _r(value: float | str, places: int) -> str:
    """``value`` rounded half up to ``places`` decimals, from its decimal text (``0.345`` -> ``0.35``)."""
    return str(Decimal(str(value)).quantize(Decimal(1).scaleb(-places), rounding=ROUND_HALF_UP))


def _startup_median(text: str, label: str) -> float:
    m = re.search(re.escape(label) + r"\s+wall median ([\d.]+) s", text)
    if m is None:
        raise ValueError(f"results/bench_startup.txt: no 'wall median' line for {label!r}")
    return float(m.group(1))


def _cold(text: str, which: str) -> tuple[float, str, float, float]:
    m = re.search(r"run 0, " + re.escape(which) + r"\s+([\d.]+) s end to end .*?; path '([^']+)', "
                  r"compile_seconds ([\d.]+), wall_seconds ([\d.]+)", text)
    if m is None:
        raise ValueError(f"results/bench_startup.txt: no cold 'run 0, {which}' line")
    return float(m.group(1)), m.group(2), float(m.group(3)), float(m.group(4))


def startup(root: Path = ROOT) -> str:
    """The start-up table of ``docs/results-engine.md`` from ``results/bench_startup.txt``."""
    text = (root / "results" / "bench_startup.txt").read_text()
    head = text.splitlines()[0]
    m = re.match(r"# (.+?)\s+\(run (\S+) (\S+) UTC, commit (\w+); (.+)\)$", head)
    if m is None:
        raise ValueError("results/bench_startup.txt: first line is not '# COMMAND (run DATE TIME UTC, commit C; ...)'")
    command, day, hours, commit, load = m.groups()
    machine = text.splitlines()[1]
    auto_s, auto_path, auto_compile, _ = _cold(text, "auto")
    idx_s, _, idx_compile, _ = _cold(text, "--path indexed")
    warm = re.search(r"last warm run: path '([^']+)', compile_seconds ([\d.]+), wall_seconds ([\d.]+)", text)
    if warm is None:
        raise ValueError("results/bench_startup.txt: no 'last warm run' line")
    fig = _startup_median(text, "otbench explore (paper, with figure)")
    nofig = _startup_median(text, "otbench explore --no-figure")
    version = _startup_median(text, "otbench --version")
    compiled = "nothing compiled" if auto_compile == 0 else f"compiling {auto_compile:.1f} s"
    rows = [
        "| `otbench explore --out DIR` (paper preset) | wall | target |",
        "| --- | --- | --- |",
        f"| first run on a fresh machine (empty numba cache), with figure | **{_r(auto_s, 2)} s** (path `{auto_path}`: "
        f"{compiled}) | under 6 s: **{'met' if auto_s < 6 else 'not met'}** |",
        f"| the same, forcing `--path indexed` (compiling) | {_r(idx_s, 1)} s (compiling {_r(idx_compile, 1)} s) | |",
        f"| warm (kernels in numba's cache), with figure | **{_r(fig, 2)} s** (path `{warm.group(1)}`: loading the kernels "
        f"{_r(warm.group(2), 2)} s, the engine {_r(warm.group(3), 2)} s) | under 1.5 s: "
        f"**{'met' if fig < 1.5 else 'not met'}** |",
        f"| warm, `--no-figure` | {_r(nofig, 2)} s | |",
        f"| `otbench --version` | {_r(version, 2)} s | |",
    ]
    caption = (f"`{command}` on {machine} ({load}), {day} {hours} UTC, commit {commit}; "
               "medians of the runs, each a fresh process timed from outside (`results/bench_startup.txt`):")
    return caption + "\n\n" + "\n".join(rows)


def rcomm(root: Path = ROOT) -> str:
    """The communication-range table of ``docs/results-engine.md`` from ``results/sweep_paper_rcomm/results.parquet``.

    Per ``r_comm``: the runs, T's minimum, median and maximum, and the share of runs with T < 1.5·M/n_a.
    """
    import pandas as pd

    d = pd.read_parquet(root / "results" / "sweep_paper_rcomm" / "results.parquet")
    d = d[d["status"] == "done"]
    lines = ["| r_comm | runs | T min | T median | T max | share with T < 1.5·M/n_a |",
             "| --- | --- | --- | --- | --- | --- |"]
    for r, g in d.groupby("param_r_comm"):
        label = "∞" if math.isinf(r) else (f"{r:g} (the paper's)" if r == 100 else f"{r:g}")
        share = (g["T"] < 1.5 * g["M"] / g["n_agents"]).mean()
        lines.append(f"| {label} | {len(g)} | {g['T'].min()} | {g['T'].median():g} | {g['T'].max()} | {share:.2f} |")
    commits = sorted({str(c) for c in d["git_commit"]})
    caption = (f"`otbench sweep sweeps/paper_rcomm.toml` (`results/sweep_paper_rcomm/`: {len(d)} runs done, "
               f"{d['seconds'].sum():.0f} s of task time; commit recorded by the runner: {', '.join(commits)}):")
    return caption + "\n\n" + "\n".join(lines)


def _sig(x: float) -> str:
    """Two decimals under 10, three significant figures under 1000, a whole number above (half up)."""
    if x < 10:
        return _r(round(x, 6), 2)
    if x < 1000:
        return str(Decimal(str(x)).quantize(Decimal(1).scaleb(-(2 - math.floor(math.log10(x)))), rounding=ROUND_HALF_UP))
    return _r(round(x, 6), 0)


_AB_TREE = re.compile(r"^  (this tree|baseline) .*\n\s+median ([\d.]+) ms \(min ([\d.]+),", re.M)


def engine_ab(root: Path = ROOT) -> str:
    """The interleaved engine A/B table of ``docs/results-engine.md`` from ``results/bench_engine_ab_s7.txt``.

    One row per run of the file against the baseline its first line names (a run with its own command line,
    against another baseline, is left out): the run's heading, both trees' medians and minima, and the ratio with
    its range over the rounds.
    """
    text = (root / "results" / "bench_engine_ab_s7.txt").read_text()
    head = text.splitlines()[0]
    base = re.search(r"--baseline <checkout of (\w+)", head)
    if base is None:
        raise ValueError("results/bench_engine_ab_s7.txt: the first line names no '--baseline <checkout of C'")
    lines = [f"| run (paper preset, seed 36, greedy, default path; time, rounds) | before ({base.group(1)}) "
             "| this tree | ratio |", "| --- | --- | --- | --- |"]
    for section in re.split(r"^## ", text, flags=re.M)[1:]:
        title = section.splitlines()[0]
        if re.search(r"^taskset ", section, re.M):
            continue
        trees = {name: (med, low) for name, med, low in _AB_TREE.findall(section)}
        ratio = re.search(r"this tree / baseline: ([\d.]+) \(median of all runs\); per round (.+)$", section, re.M)
        rounds = re.search(r"(\d+) rounds x (\d+) timed runs", section)
        steps = re.search(r"T = (\d+), agent-steps (\d+)", section)
        if len(trees) != 2 or ratio is None or rounds is None or steps is None:
            raise ValueError(f"results/bench_engine_ab_s7.txt: run {title!r} lacks a tree, ratio or rounds line")
        per = [float(x) for x in ratio.group(2).split(",")]
        (bm, bl), (tm, tl) = trees["baseline"], trees["this tree"]
        lines.append(f"| {title.split('. ', 1)[1]}; {rounds.group(1)} rounds (T = {steps.group(1)}, "
                     f"{steps.group(2)} agent-steps) | {bm} ms median (min {bl}) | {tm} ms (min {tl}) | "
                     f"{ratio.group(1)} (per round {min(per):.2f}–{max(per):.2f}) |")
    caption = (f"`taskset -c 0 python benchmarks/bench_engine_ab.py --baseline <checkout of {base.group(1)}> --rounds R "
               "--repeats 7` (`results/bench_engine_ab_s7.txt`: runs of one day, the file names its UTC times, not the "
               "date; each row's time and commit in its first cell; this project's 2-core machine, pinned to core 0):")
    return caption + "\n\n" + "\n".join(lines)


def _machine(text: str) -> str:
    keys = dict(re.findall(r"^  (python|processor|numpy|numba|cores available)\s+(.+)$", text, re.M))
    return (f"{keys.get('processor', '?')}, {keys.get('cores available', '?')} core(s) available, python "
            f"{keys.get('python', '?')}, numpy {keys.get('numpy', '?')}, numba {keys.get('numba', '?')}")


def planner(root: Path = ROOT) -> str:
    """The planner table of ``docs/results-engine.md`` (median µs per call against h) from ``results/bench_planner.txt``."""
    text = (root / "results" / "bench_planner.txt").read_text()
    rows = re.findall(r"^\s*(\d+)\s+([\d.]+) \([^)]*\)\s+([\d.]+) \(", text, re.M)
    if not rows:
        raise ValueError("results/bench_planner.txt: no 'h  brute (numba)  dp (numba)' rows")
    hs = [h for h, _, _ in rows]
    brute = [_sig(float(b)) for _, b, _ in rows]
    dp = [_sig(float(d)) for _, _, d in rows]
    last = "brute" if float(rows[-1][1]) < float(rows[-1][2]) else "dp"
    (brute if last == "brute" else dp)[-1] = f"**{(brute if last == 'brute' else dp)[-1]}**"
    lines = ["| h | " + " | ".join(hs) + " |", "| --- | " + " | ".join("---" for _ in hs) + " |",
             "| brute force, h! orderings (numba) | " + " | ".join(brute) + " |",
             "| Held–Karp + exact search (numba) | " + " | ".join(dp) + " |"]
    caption = (f"`python benchmarks/bench_planner.py` (`results/bench_planner.txt`; {_machine(text)}; the file "
               "records no date or commit), median µs per call over 7 passes:")
    return caption + "\n\n" + "\n".join(lines)


def scale(root: Path = ROOT) -> str:
    """The per-agent-step-against-N table of ``docs/results-engine.md`` from ``results/bench_scale.txt``."""
    text = (root / "results" / "bench_scale.txt").read_text()
    rows = re.findall(r"^\s+(\d+)\s+(\d+)\s+(\d+)\s+([\d.]+)us\s+([\d.]+)us\s+([\d.na]+)us\s+(\S+)$", text, re.M)
    slope = re.search(r"indexed ([\d.]+), W_UB every step ([\d.]+), all distances ([\d.]+)", text)
    if not rows or slope is None:
        raise ValueError("results/bench_scale.txt: no per-N rows or no 'fitted slope' line")
    lines = ["| N | T | agent-steps | indexed (default) | W_UB at every step | all N distances kept (a watched run) |",
             "| --- | --- | --- | --- | --- | --- |"]
    for n, t, steps, idx, wub, alld, _same in rows:
        alls = "(not run)" if alld == "nan" else f"{_sig(float(alld))} µs"
        lines.append(f"| {int(n):,} | {int(t):,} | {int(steps):,} | {_sig(float(idx))} µs | {_sig(float(wub))} µs | {alls} |")
    a, b, c = (_r(x, 2) for x in slope.groups())
    lines.append(f"| **fitted slope of log(time) on log(N)** | | | **{a}** | {b} | {c} |")
    caption = (f"`python benchmarks/bench_scale.py` (`results/bench_scale.txt`; {_machine(text)}; the file records "
               "no date or commit), medians of 3 runs:")
    return caption + "\n\n" + "\n".join(lines)


def transport(root: Path = ROOT) -> str:
    """The transport bench's answer table (fastest solver per family, size and accuracy) from ``results/bench_transport/``.

    The table is ``otbench.bench.transport.report``'s one-table answer of the combined runs (the main run and
    ``runs/*/``), as ``otbench bench report results/bench_transport`` writes it into ``report.md``.
    """
    from otbench.bench.transport.report import answer_table, fastest_markdown, read_combined

    folder = root / "results" / "bench_transport"
    table = read_combined(folder)
    runs = sorted(set(table["run_id"])) if "run_id" in table.columns else []
    report = (folder / "report.md").read_text()
    machine = re.search(r"^- Machine: (.+?)\.$", report, re.M)
    measured = re.search(r"^Measured (\S+) ", report, re.M)
    if machine is None or measured is None:
        raise ValueError("results/bench_transport/report.md: no 'Measured DATE' or '- Machine:' line")
    commit = re.search(r"otbench \S+ \(git ([\w+]+)\)", report)
    caption = (f"`otbench bench transport --out results/bench_transport` plus the supplementary runs of "
               f"`results/bench_transport/runs/` ({len(runs) or 'its'} runs, commands in `report.md`), "
               f"{measured.group(1)}, commit {commit.group(1) if commit else 'unrecorded'}, on {machine.group(1)}")
    return caption + ":\n\n" + fastest_markdown(answer_table(table)).strip()


_ROW = re.compile(r"^(\w+)\s+(\d+) (euclidean|sqeuclidean)\s+(\S+)\s+(-|.+?)\s+(optimal|approximate|crashed|\w+)\s+"
                  r"(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s+(\d+)$")


def _entropic_runs(text: str) -> list[dict]:
    runs = []
    for block in text.split("# ===== run ")[1:]:
        head = dict(re.findall(r"^(command|date|machine): (.+)$", block, re.M))
        cap = re.search(r"entropic cap (\d+) s at n <= (\d+), (\d+) s above", block)
        rows = []
        for line in block.splitlines():
            m = _ROW.match(line.strip())
            if m:
                fam, n, cost, solver, setting, status, solve, _cert, err, lo, width, _runs = m.groups()
                rows.append({"n": int(n), "cost": cost, "solver": solver, "setting": setting, "status": status,
                             "solve": float(solve), "err": _num(err), "lo": _num(lo), "width": _num(width)})
        runs.append({**head, "cap": tuple(int(c) for c in cap.groups()) if cap else None, "rows": rows})
    return runs


def _num(cell: str) -> float:
    return math.nan if cell == "-" else float(cell)


def _pct(v: float) -> str:
    """``v`` as a percentage with two significant figures and no exponent (0.4 -> '40', 0.0099 -> '0.99')."""
    p = v * 100
    digits = 1 - math.floor(math.log10(abs(p)))
    return f"{round(p, digits):.{max(digits, 0)}f}"


def _eps(x: str) -> str:
    mant, _, exp = f"{float(x):.0e}".partition("e")
    return f"{mant}e{int(exp)}"


def _setting(row: dict, cap: tuple | None) -> str:
    name = "GeomLoss" if row["solver"] == "geomloss" else f"`{row['solver']}`"
    params = dict(p.split("=", 1) for p in row["setting"].split())
    parts = [f"{name} ε {_eps(params['epsilon'])}"] + [f"{k} {v}" for k, v in params.items()
                                                        if k not in ("epsilon", "max_iter", "inner_iter", "chunk")]
    if cap is not None and row["solve"] > (cap[0] if row["n"] <= cap[1] else cap[2]):
        parts.append("capped")
    return ", ".join(parts) + f", {_r(row['solve'], 1)} s"


def entropic(root: Path = ROOT) -> str:
    """The entropic-against-exact table of ``docs/transport.md`` from ``results/transport/bench_entropic.txt``.

    One row per (n, cost) and run of the file whose exact solve did not crash and that has entropic rows, unless a
    later run has the same (n, cost) with at least the same entropic solvers (then the later one stands): a run
    of other solvers (``--solvers``) adds rows beside the earlier ones, each against the exact time of its own
    run. A row gives the exact solver and its time, how many entropic settings reached a value within 1e-2 of W,
    the best value (smallest ``err``) and the best lower bound (smallest ``lo-err``) with their settings.
    """
    runs = _entropic_runs((root / "results" / "transport" / "bench_entropic.txt").read_text())
    chosen: dict[tuple[int, str, int], list[dict]] = {}
    for i, run in enumerate(runs):
        for key in sorted({(r["n"], r["cost"]) for r in run["rows"]}):
            rows = [r for r in run["rows"] if (r["n"], r["cost"]) == key]
            names = {r["solver"] for r in rows if not r["solver"].startswith("exact:")}
            if not names or not any(r["solver"].startswith("exact:") and r["status"] != "crashed" for r in rows):
                continue
            for old in [k for k in chosen if k[:2] == key]:
                if {r["solver"] for r in chosen[old] if not r["solver"].startswith("exact:")} <= names:
                    del chosen[old]
            chosen[(*key, i)] = rows
    lines = ["| n × m, cost | exact (certified) | entropic settings within 1e-2 | best entropic value "
             "| best entropic lower bound | run |", "| --- | --- | --- | --- | --- | --- |"]
    for (n, cost, i), rows in sorted(chosen.items()):
        run = runs[i]
        exact = next(r for r in rows if r["solver"].startswith("exact:"))
        ent = [r for r in rows if not r["solver"].startswith("exact:")]
        ex = f"`{exact['solver'].split(':', 1)[1]}` {_r(exact['solve'], 2)} s"
        if exact["status"] != "optimal":
            ex += f" (width {exact['width']:.1e}: not closed to 1e-9)".replace("e-0", "e-")
        good = sum(r["err"] <= 1e-2 for r in ent)
        best = min(ent, key=lambda r: r["err"])
        low = min(ent, key=lambda r: r["lo"])
        low_cell = f"{_pct(low['lo'])} % below W (" + ("same run" if low is best else _setting(low, run["cap"])) + ")"
        size = "1600²" if n == 1600 else ("10⁴" if n == 10000 else f"{n}²")
        lines.append(f"| {size}, {'W1' if cost == 'euclidean' else 'W2²'} | {ex} | "
                     f"{'none' if good == 0 else good} of {len(ent)} | {_pct(best['err'])} % off "
                     f"({_setting(best, run['cap'])}) | {low_cell} | {i + 1} |")
    heads = "; ".join(f"run {i + 1}: `{r['command']}`, {r['date']}" for i, r in enumerate(runs))
    loads = ", ".join(re.search(r"load average at start ([\d.]+)", r.get("machine", "")).group(1) for r in runs)
    machine = runs[-1].get("machine", "").split(",")[0]
    caption = (f"From `results/transport/bench_entropic.txt` ({heads}; {machine}, 2 cores shared with other work, "
               f"load average at the start of each run {loads}: absolute times inflated, ratios within a run are "
               "the figure; every solve single-threaded):")
    return caption + "\n\n" + "\n".join(lines)


_DOT = re.compile(r"^(\w+)\s+(\d+) (euclidean|sqeuclidean)\s+(otbench|pot)\s+(\S+)\s+(\d+)x(\d+)\s+(\w+)\s+W=(\S+)\s+"
                  r"([\d.]+) s\s+(\d+) MB \(\+(\d+)\)(?: gap (\S+) \[([\w-]+)\])?")


def _dotmark_file(path: Path) -> tuple[list[dict], list[tuple[str, str]]]:
    """The solve lines of a ``bench_dotmark.py`` output and its (command, date) headers."""
    rows, heads, command = [], [], None
    for line in path.read_text().splitlines():
        if line.startswith("# python "):
            command = line[2:]
        elif command is not None and re.match(r"# \d{4}-\d\d-\d\d ", line):
            heads.append((command, line[2:].split(",")[0]))
            command = None
        m = _DOT.match(line)
        if m:
            cls, res, cost, who, pair, n, mm, status, w, sec, rss, plus, gap, solver = m.groups()
            rows.append({"class": cls, "res": int(res), "cost": cost, "who": who, "pair": pair, "n": int(n),
                         "m": int(mm), "status": status, "seconds": float(sec), "rss": int(rss),
                         "gap": None if gap is None else float(gap), "solver": solver})
    return rows, heads


def _median(values: list[float]) -> float:
    v = sorted(values)
    return v[len(v) // 2] if len(v) % 2 else (v[len(v) // 2 - 1] + v[len(v) // 2]) / 2


def _secs(x: float) -> str:
    """Seconds, two decimals under 10 s and one above (half up from the decimal text)."""
    return f"{_r(round(x, 6), 2 if x < 10 else 1)} s"


def _cost(cost: str) -> str:
    return "W1" if cost == "euclidean" else "W2²"


def _heads_md(path: str, heads: list[tuple[str, str]]) -> str:
    return f"`{path}`: " + "; ".join(f"`{c}`, {d}" for c, d in heads)


def dotmark(root: Path = ROOT) -> str:
    """The real DOTmark summary of ``docs/transport-families.md`` (32² and 64²) from ``results/transport/dotmark_real.txt``.

    Per resolution and cost: how many class pairs the default exact solver certified optimal, the relative gaps
    where it did not, the median (and range) of its time and its largest peak RSS, and the median (and range)
    over the pairs of POT's ``ot.emd2``'s time over its time, where the file has both.
    """
    rows, heads = _dotmark_file(root / "results" / "transport" / "dotmark_real.txt")
    lines = ["| resolution, cost | class pairs | certified optimal | not certified: gap (class) | default solver: time "
             "median (min–max) | largest peak RSS | `ot.emd2` time / default's, median (min–max) |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for res, cost in sorted({(r["res"], r["cost"]) for r in rows}, key=lambda k: (k[0], k[1] != "euclidean")):
        ours = [r for r in rows if (r["res"], r["cost"], r["who"]) == (res, cost, "otbench")]
        pot = {r["class"]: r["seconds"] for r in rows if (r["res"], r["cost"], r["who"]) == (res, cost, "pot")}
        bad = [f"{r['gap']:.1e} ({r['class']})".replace("e-0", "e-") for r in ours if r["status"] != "optimal"]
        times = [r["seconds"] for r in ours]
        solvers = ", ".join(f"`{s}`" for s in sorted({r["solver"] for r in ours}))
        ratios = [pot[r["class"]] / r["seconds"] for r in ours if r["class"] in pot]
        ratio = (f"{_median(ratios):.2f} ({min(ratios):.2f}–{max(ratios):.2f}, {len(ratios)} pairs)"
                 if ratios else "not run")
        lines.append(f"| {res}², {_cost(cost)} | {len(ours)} | {sum(r['status'] == 'optimal' for r in ours)} | "
                     f"{', '.join(bad) or 'none'} | {solvers} {_secs(_median(times))} ({_secs(min(times))}–{_secs(max(times))}) | "
                     f"{max(r['rss'] for r in ours)} MB | {ratio} |")
    caption = (f"From {_heads_md('results/transport/dotmark_real.txt', heads)} (pair 1001-1002 of every class, one "
               "solve per child process, single-threaded, on this project's 2-core machine shared with other jobs: "
               "times are rough; the medians are over the file's lines; the file records no commit):")
    return caption + "\n\n" + "\n".join(lines)


def dotmark128(root: Path = ROOT) -> str:
    """The 128² real DOTmark solves of ``docs/transport-families.md``, one row per solve, from ``dotmark_real_128.txt``."""
    rows, heads = _dotmark_file(root / "results" / "transport" / "dotmark_real_128.txt")
    lines = ["| class | cost | n × m | status (relative gap) | solver | time | peak RSS |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        gap = f"{r['gap']:.1e}".replace("e-0", "e-")
        lines.append(f"| {r['class']} | {_cost(r['cost'])} | {r['n']} × {r['m']} | {r['status']} ({gap}) | "
                     f"`{r['solver']}` | {_secs(r['seconds'])} | {r['rss']} MB |")
    caption = (f"From {_heads_md('results/transport/dotmark_real_128.txt', heads)} (pair 1001-1002, one solve per "
               "child process, single-threaded, on the same shared 2-core machine: times are rough; no commit recorded):")
    return caption + "\n\n" + "\n".join(lines)


TABLES = {"startup": startup, "rcomm": rcomm, "engine_ab": engine_ab, "planner": planner, "scale": scale, "transport": transport, "entropic": entropic, "dotmark": dotmark,
          "dotmark128": dotmark128}
#: The docs pages that hold the tables, each between ``<!-- table: NAME -->`` and ``<!-- /table -->``.
PAGES = ("docs/results-engine.md", "docs/transport.md", "docs/transport-families.md")
BLOCK = re.compile(r"<!-- table: (\w+) -->\n\n(.*?)\n\n<!-- /table -->", re.S)


def stale_blocks(page: str, root: Path = ROOT) -> list[str]:
    """The names of the table blocks of ``page`` (a page's text) that differ from what their function prints.

    A block whose name is not in :data:`TABLES` is reported too.
    """
    made: dict[str, str] = {}
    stale = []
    for name, block in BLOCK.findall(page):
        if name not in TABLES:
            stale.append(name)
            continue
        if name not in made:
            made[name] = TABLES[name](root)
        if block != made[name]:
            stale.append(name)
    return stale


def write_pages(root: Path = ROOT) -> list[str]:
    """Rewrite every table block of :data:`PAGES` from the raw files; the pages that changed."""
    changed = []
    for page in PAGES:
        path = root / page
        text = path.read_text()
        new = BLOCK.sub(lambda m: f"<!-- table: {m.group(1)} -->\n\n{TABLES[m.group(1)](root)}\n\n<!-- /table -->", text)
        if new != text:
            path.write_text(new)
            changed.append(page)
    return changed


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("table", nargs="?", choices=sorted(TABLES))
    p.add_argument("--write", action="store_true", help="rewrite the table blocks of the docs pages")
    args = p.parse_args(argv)
    if args.write:
        print("\n".join(f"rewrote {page}" for page in write_pages()) or "every block is up to date")
    elif args.table:
        print(TABLES[args.table]())
    else:
        p.error("name a table or give --write")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
