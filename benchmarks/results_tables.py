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
    python benchmarks/results_tables.py dotmark64_w1   # docs/transport-families.md, .../dotmark_real_64_w1.txt
    python benchmarks/results_tables.py dotmark128     # docs/transport-families.md, results/transport/dotmark_real_128.txt
    python benchmarks/results_tables.py dotmark128_w1  # docs/transport-families.md, .../dotmark_real_128_w1.txt
    python benchmarks/results_tables.py dotmark256     # docs/transport-families.md, results/transport/dotmark_real_256.txt
    python benchmarks/results_tables.py dotmark_grid   # docs/transport-families.md, results/transport/dotmark_grid_flow.txt
    python benchmarks/results_tables.py dotmark_grid_large  # docs/transport-families.md, .../dotmark_grid_flow_large.txt
    python benchmarks/results_tables.py paper_seeds    # docs/results-engine.md, from results/paper_seeds.csv
    python benchmarks/results_tables.py steplp         # docs/results-engine.md, from results/bench/steplp/steplp.parquet
    python benchmarks/results_tables.py validate_bound # docs/results-engine.md, from results/bound_*/ (bound.csv, settings.json)
    python benchmarks/results_tables.py bound_trace_paper  # docs/results-engine.md, from results/bound_trace_paper/
    python benchmarks/results_tables.py bound_trace_100    # docs/results-engine.md, from the two bound-trace sweeps
    python benchmarks/results_tables.py compare_full   # docs/results-compare.md (also compare_full_paired,
                                                       # compare_full_along, compare_reduced, step_cost)
    python benchmarks/results_tables.py lemon          # docs/transport.md, from results/transport/bench_lemon.txt
                                                       # (also lemon_shortlist)
    python benchmarks/results_tables.py transport_scale    # docs/transport.md (also transport_multiscale)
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
            parts = line[2:].split(", ")
            commit = next((f", {q}" for q in parts if q.startswith("commit ")), "")
            heads.append((command, parts[0] + commit))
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
    return _dotmark_summary(root, "dotmark_real.txt")


def dotmark64_w1(root: Path = ROOT) -> str:
    """The same summary for W1 at 64², re-measured on a less loaded machine (``results/transport/dotmark_real_64_w1.txt``)."""
    return _dotmark_summary(root, "dotmark_real_64_w1.txt")


def dotmark_grid(root: Path = ROOT) -> str:
    """The same summary for W2² with the default exact solver's ``grid-flow`` rule (``results/transport/dotmark_grid_flow.txt``)."""
    return _dotmark_summary(root, "dotmark_grid_flow.txt")


def _dotmark_summary(root: Path, name: str) -> str:
    rows, heads = _dotmark_file(root / "results" / "transport" / name)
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
    caption = (f"From {_heads_md('results/transport/' + name, heads)} (pair 1001-1002 of every class, one "
               "solve per child process, single-threaded, on this project's 2-core machine shared with other jobs: "
               "times are rough; the medians are over the file's lines"
               + ("" if all(", commit " in d for _, d in heads) else "; the file records no commit") + "):")
    return caption + "\n\n" + "\n".join(lines)


def dotmark128(root: Path = ROOT) -> str:
    """The 128² real DOTmark solves of ``docs/transport-families.md``, one row per solve, from ``dotmark_real_128.txt``."""
    return _dotmark_rows(root, "dotmark_real_128.txt")


def dotmark128_w1(root: Path = ROOT) -> str:
    """The 128² W1 solves re-measured on a less loaded machine, one row per solve, from ``dotmark_real_128_w1.txt``."""
    return _dotmark_rows(root, "dotmark_real_128_w1.txt")


def dotmark256(root: Path = ROOT) -> str:
    """The 256² real DOTmark solves of the default exact solver (W1), one row per solve, from ``dotmark_real_256.txt``."""
    return _dotmark_rows(root, "dotmark_real_256.txt")


def dotmark_grid_large(root: Path = ROOT) -> str:
    """The 128² and 256² W2² solves by ``grid-flow``, one row per solve, from ``dotmark_grid_flow_large.txt``."""
    return _dotmark_rows(root, "dotmark_grid_flow_large.txt")


def _dotmark_rows(root: Path, name: str) -> str:
    rows, heads = _dotmark_file(root / "results" / "transport" / name)
    lines = ["| class | cost | n × m | status (relative gap) | solver | time | peak RSS |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        gap = f"{r['gap']:.1e}".replace("e-0", "e-")
        lines.append(f"| {r['class']} | {_cost(r['cost'])} | {r['n']} × {r['m']} | {r['status']} ({gap}) | "
                     f"`{r['solver']}` | {_secs(r['seconds'])} | {r['rss']} MB |")
    caption = (f"From {_heads_md('results/transport/' + name, heads)} (pair 1001-1002, one solve per "
               "child process, single-threaded, on the same shared 2-core machine: times are rough; no commit recorded):")
    return caption + "\n\n" + "\n".join(lines)


# ---- the strategy comparison (docs/results-compare.md) ---------------------------------------------------------


def _compare_script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("compare_readme_table", ROOT / "benchmarks" / "compare_readme_table.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _compare_caption(folder: Path) -> str:
    """The command, dates and commits of a comparison folder, from its ``compare.json``, ``manifest.json``,
    ``runs.parquet`` (each row's commit and whether the tree was clean) and ``run.log`` (rows replaced)."""
    import json

    import pandas as pd

    rel = folder.relative_to(folder.parents[2]).as_posix()
    command = json.loads((folder / "compare.json").read_text())["command"]
    written = json.loads((folder / "manifest.json").read_text())["written_at"][:10]
    runs = pd.read_parquet(folder / "runs.parquet", columns=["strategy", "git_commit", "git_dirty"])
    parts = []
    for (commit, dirty), g in runs.groupby(["git_commit", "git_dirty"], sort=False):
        names = ", ".join(sorted(set(g["strategy"])))
        parts.append(f"{len(g)} runs ({names}) at commit {commit[:7]}{' (dirty tree)' if dirty == 'true' else ' (clean tree)'}")
    replaced = re.findall(r"^# (\S+(?:, \S+)*) replaced by `([^`]+)`", (folder / "run.log").read_text(), re.M)
    repl = "".join(f"; {who} replaced by `{cmd}` (`benchmarks/compare_replace_strategies.py`)" for who, cmd in replaced)
    return (f"`{command}` (`{rel}/`; written {written}{repl}; {'; '.join(parts)}; "
            "the files do not record the machine):")


def _compare_block(folder: Path, which: str, steps=None) -> str:
    import pandas as pd

    script = _compare_script()
    runs = pd.read_parquet(folder / "runs.parquet")
    if which == "summary":
        lines = script.summary(runs)
    elif which == "paired":
        lines = script.paired(runs)
    else:
        lines = script.along(pd.read_parquet(folder / "curves.parquet"), steps)
    return _compare_caption(folder) + "\n\n" + "\n".join(lines)


def compare_full(root: Path = ROOT) -> str:
    """Per strategy, mean [95 % CI] over the seeds at step M, of ``results/compare/paper_full_20_all/``."""
    return _compare_block(root / "results" / "compare" / "paper_full_20_all", "summary")


def compare_full_paired(root: Path = ROOT) -> str:
    """The paired differences ``paper − strategy`` over the seeds of ``results/compare/paper_full_20_all/``."""
    return _compare_block(root / "results" / "compare" / "paper_full_20_all", "paired")


def compare_full_along(root: Path = ROOT) -> str:
    """The team's W1 along the run (mean [95 % CI] at grid steps) of ``results/compare/paper_full_20_all/``."""
    return _compare_block(root / "results" / "compare" / "paper_full_20_all", "along",
                          [250, 500, 750, 1000, 1250, 1500, 2000, 3000])


def compare_reduced(root: Path = ROOT) -> str:
    """Per strategy, mean [95 % CI] over the seeds at step M, of ``results/compare/paper_N400_M750/``."""
    return _compare_block(root / "results" / "compare" / "paper_N400_M750", "summary")


def step_cost(root: Path = ROOT) -> str:
    """The µs per agent-step of every strategy on each path, from ``results/compare/step_cost.csv``."""
    import pandas as pd

    d = pd.read_csv(root / "results" / "compare" / "step_cost.csv")
    text = (root / "results" / "compare" / "step_cost.txt").read_text()
    machine = re.search(r"^machine: (.+)$", text, re.M)
    paths = ["indexed", "compiled", "reference"]
    order = ["paper", "lawnmower", "random-walk", "lloyd", "ergodic", "d2oc"]
    names = order + sorted(set(d["strategy"]) - set(order))
    lines = ["| strategy | indexed path | compiled path | reference path (numpy) | T (median) | agent-steps (median) |",
             "|---|---|---|---|---|---|"]
    for name in names:
        g = d[d["strategy"] == name].set_index("path")
        cells = [f"{g.loc[p, 'us_per_agent_step_median']:.1f} µs" if p in g.index else "–" for p in paths]
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {int(g['T_median'].iloc[0])} | "
                     f"{int(g['agent_steps_median'].iloc[0])} |")
    caption = ("`taskset -c 1 python benchmarks/bench_strategies.py --seeds 0-2 --csv results/compare/step_cost.csv` "
               f"(`results/compare/step_cost.csv`, printed output `step_cost.txt`; {machine.group(1) if machine else 'machine not recorded'}; "
               "the files record no date or commit), median over seeds 0–2:")
    return caption + "\n\n" + "\n".join(lines)


def paper_seeds(root: Path = ROOT) -> str:
    """The split of the paper preset's runs over seeds 0–99, from ``results/paper_seeds.csv``.

    A run is fast when T < 1.5·M/n_a (1500 at the paper's M = 3000 with three agents); per group: the runs, T's
    range and median, and for the fast group the range of the step at which all three agents are connected and
    its 10 %–90 % quantiles (nearest rank); for the slow group the runs in which the three never all connect
    before T.
    """
    import numpy as np
    import pandas as pd

    d = pd.read_csv(root / "results" / "paper_seeds.csv")
    fast, slow = d[d["T"] < 1500], d[d["T"] >= 1500]
    q10, q90 = (int(np.quantile(fast["all_connected_t"], q, method="nearest")) for q in (0.1, 0.9))
    never = int((slow["all_connected_t"].isna() | (slow["all_connected_t"] >= slow["T"])).sum())
    lines = ["| runs | T | what happens |", "| --- | --- | --- |",
             f"| {len(fast)} of {len(d)} | {fast['T'].min()}–{fast['T'].max()} (median {fast['T'].median():g}) | "
             f"all three agents meet while finishing the lower clusters (all connected at "
             f"t = {int(fast['all_connected_t'].min())}–{int(fast['all_connected_t'].max())}, 80 % within {q10}–{q90}), "
             "then share the last cluster, as in the paper |",
             f"| {len(slow)} of {len(d)} | {slow['T'].min()}–{slow['T'].max()} (median {slow['T'].median():g}) | "
             f"one agent never meets the other two before they finish "
             f"({'in every one of them' if never == len(slow) else f'in {never} of them'} the three are not all "
             "connected before T); it covers most of the map alone |"]
    caption = ("`benchmarks/paper_seed_distance.py --recompute` (`run_seeds(paper_scenario(), range(100))`, "
               "`results/paper_seeds.csv`; the file records no date, machine or commit; "
               "`tests/test_results_reproduce_paper_tables.py` re-runs seed 36), a run fast when T < 1.5·M/n_a:")
    return caption + "\n\n" + "\n".join(lines)


# ---- Theorem 1's bound (docs/results-engine.md) -----------------------------------------------------------------


def _g(x: float, digits: int = 3) -> str:
    """``x`` with ``digits`` significant figures, in plain notation where it fits (``1.1e-12`` stays an exponent)."""
    if x != 0 and abs(x) < 1e-3:
        return f"{x:.1e}".replace("e-0", "e-")
    return f"{x:.{digits}g}" if abs(x) < 10 ** digits else f"{x:.0f}"


#: The validate-bound folders of ``results/``, in the table's order.
_BOUND_FOLDERS = ("bound_single", "bound_multi", "bound_paper", "bound_paper_full")


def _bound_instances(table) -> str:
    rnd, pap = table[table["kind"] == "random"], table[table["kind"] == "paper"]
    parts = []
    if len(rnd):
        lo, hi = int(min(rnd["N"].min(), rnd["M"].min())), int(max(rnd["N"].max(), rnd["M"].max()))
        a0, a1 = int(rnd["n_agents"].min()), int(rnd["n_agents"].max())
        agents = "1 agent" if a1 == 1 else f"{a0}–{a1} agents"
        parts.append(f"{rnd['instance'].nunique()} random, {agents}, N, M ∈ [{lo}, {hi}]")
    if len(pap):
        sizes = sorted({(int(n), int(m)) for n, m in zip(pap["N"], pap["M"])})
        seeds = sorted({int(s) for s in pap["seed"]})
        parts.append("the paper preset (seed " + ", ".join(map(str, seeds)) + ") at " +
                     " and ".join(f"{n}×{m}" for n, m in sizes))
    return " + ".join(parts)


def _manifest(folder: Path) -> str:
    """``written DATE at commit C (clean tree)`` from a run folder's ``manifest.json``, or what it lacks."""
    import json

    path = folder / "manifest.json"
    if not path.is_file():
        return "no manifest: date and commit not recorded"
    m = json.loads(path.read_text())
    commit = m.get("git_commit", "unknown")
    tree = {"false": "clean tree", "true": "dirty tree"}.get(m.get("git_dirty"), "tree state unknown")
    return f"written {m['written_at'][:10]}, commit {commit[:7] if commit != 'unknown' else 'not recorded'} ({tree})"


def _bound_settings(folder: Path) -> str:
    import json

    path = folder / "settings.json"
    if not path.is_file():
        return "no settings recorded; " + _manifest(folder)
    return f"`{json.loads(path.read_text())['command']}`, {_manifest(folder)}"


def validate_bound(root: Path = ROOT) -> str:
    """Theorem 1's bound against the exact W (``otbench validate-bound``), from ``results/bound_*/bound.csv``.

    One row per folder and reading: :func:`otbench.bound.validate.bound_summary` of the folder's table (steps
    checked, certified violations and in how many instances, the largest W − W_UB, the median over instances of
    each instance's median W_UB / W and the largest W_UB / W of any step, what a zero shows).
    """
    import pandas as pd

    from otbench.bound.validate import bound_summary

    lines = ["| folder | instances | reading of W^k(t) | what a zero shows | steps checked | violations "
             "| max(W − W_UB) | W_UB / W: median of per-instance medians / min / max |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    commands = []
    for name in _BOUND_FOLDERS:
        folder = root / "results" / name
        table = pd.read_csv(folder / "bound.csv")
        g = bound_summary(table)
        inst = _bound_instances(table)
        commands.append(f"`{name}/`: {_bound_settings(folder)}")
        for d, r in g.iterrows():
            reading = "Assumption 1" if d == "share" and table["n_agents"].max() == 1 else f"`{d}`"
            viol = f"**{r['violations']}**" if (r["violations"] or d == "trajectory" or table["n_agents"].max() == 1) else "0"
            if r["violations"]:
                viol += f" (in {r['instances_violated']} of {r['instances']} instances)"
            lines.append(f"| `{name}` | {inst} | {reading} | {r['what_a_zero_shows']} | {r['steps']:,} | {viol} | "
                         f"{_g(r['max_w_minus_ub'])} | {r['median_of_instance_medians']:.3f} / {r['ratio_min']:.3f} / "
                         f"{r['ratio_max']:.3f} |")
    caption = ("`otbench validate-bound` (the default exact solver: POT's network simplex; " + "; ".join(commands) +
               "; single-threaded on this project's 2-core machine, which the files do not name):")
    return caption + "\n\n" + "\n".join(lines)


def bound_trace_paper(root: Path = ROOT) -> str:
    """Theorem 1 at every step of the paper's run, per series, from ``results/bound_trace_paper/trace.parquet``.

    Per series (each agent's literal W, the team's two readings): the steps, the exact solves and quick
    re-solves, the certified failures of the bound (``violation``: ``w_lower`` above the bound) and the first
    failing step, the largest certified excess ``w_lower − bound``, bound / W (``ratio``) over the steps before
    the first failure (the team: median, 10 % and 90 % quantiles and the largest over every step) and W's
    interval against the bound at T.
    """
    import json

    import pandas as pd

    folder = root / "results" / "bound_trace_paper"
    t = pd.read_parquet(folder / "trace.parquet")
    summary = json.loads((folder / "summary.json").read_text())
    log = (folder / "run.log").read_text().splitlines()[0]
    lines = ["| series | steps | exact solves (+ quick re-solves) | W_UB fails (certified) | largest W − bound "
             "| bound / W | at T: W [certified interval] / bound |", "| --- | --- | --- | --- | --- | --- | --- |"]
    order = [("literal", a) for a in sorted(set(t.loc[t["reading"] == "literal", "agent"]))] + \
            [(r, -1) for r in ("assumption1", "empirical") if r in set(t["reading"])]
    for reading, agent in order:
        g = t[(t["reading"] == reading) & (t["agent"] == agent)].sort_values("step")
        last = g.iloc[-1]
        viol = g[g["violation"]]
        name = f"agent {agent}, literal" if agent >= 0 else f"team, `{reading}`"
        solves = f"{int(g['solved'].sum())} (+{int(g['refined'].sum())})"
        at_t = f"{last['w']:.1f} [{last['w_lower']:.1f}, {last['w_upper']:.1f}] / {last['bound']:.2f}"
        if agent >= 0:
            first = int(viol["step"].min()) if len(viol) else None
            every = first is not None and len(viol) == int((g["step"] >= first).sum())
            fails = (f"**{len(viol)}** ({'every step from' if every else 'first at'} t = {first})" if first else "0")
            before = g[g["step"] < first] if first else g
            excess = f"{(viol['w_lower'] - viol['bound']).max():.0f}" if len(viol) else "—"
            ratio = (f"median {before['ratio'].median():.4f}, max {before['ratio'].max():.4f} over its "
                     f"{len(before)} steps before that; {last['ratio']:.3f} at T")
        else:
            fails = f"{len(viol)} (consistency check: a feasible plan's cost)"
            excess = "—"
            q = g["ratio"].quantile([0.1, 0.9]).tolist()
            ratio = f"median {g['ratio'].median():.3f} [{q[0]:.3f}, {q[1]:.3f}], max {g['ratio'].max():.3f}"
        lines.append(f"| {name} | {len(g)} | {solves} | {fails} | {excess} | {ratio} | {at_t} |")
    p = summary["params"]
    manifest = json.loads((folder / "manifest.json").read_text())
    commit = (f"`manifest.json`: commit {manifest['git_commit'][:7]}, dirty {manifest.get('git_dirty', '-')}"
              if manifest.get("git_commit") else "its commit is the tree named in `run.log`, `manifest.json` records none")
    caption = (f"`{log.lstrip('# ').split(';', 1)[0]}` ({log.split(';', 1)[1].strip()}; solver `{p['solver']}`, "
               f"rtol {p['rtol']}, team rtol {p['team_rtol']}; `results/bound_trace_paper/`: {commit}; "
               f"written {manifest['written_at'][:10]}):")
    return caption + "\n\n" + "\n".join(lines)


def _trace_sweep(root: Path, name: str) -> tuple[dict, str]:
    import pandas as pd

    from otbench.bound.statistics import sweep_statistics

    folder = root / "results" / name
    stats = sweep_statistics(pd.read_parquet(folder / "results.parquet"))
    head = (folder / "stats.txt").read_text().splitlines()[0]
    m = re.search(r"\(sweep: (.+?); (.+)\)$", head)
    if m is None:
        raise ValueError(f"results/{name}/stats.txt: first line names no '(sweep: COMMAND; ...)'")
    return stats, f"`{m.group(1)}` ({m.group(2)})"


def bound_trace_100(root: Path = ROOT) -> str:
    """Theorem 1 over 100 draws of the paper's map, from the two bound-trace sweeps' ``results.parquet``.

    :func:`otbench.bound.statistics.sweep_statistics` of each sweep: the literal series' failures (the every-100th-step
    sweep's systematic sample on the grid alone, and every traced row of each), the largest excess and the
    team bound's tightness under both readings (the every-300th-step sweep).
    """
    lit, lit_cmd = _trace_sweep(root, "bound_trace_100_literal")
    full, full_cmd = _trace_sweep(root, "bound_trace_100")
    agents = ", ".join(f"{k} agents in {v}" for k, v in sorted(lit["agents_failing"].items(), reverse=True))
    same = "both sweeps" if lit["agents_failing"] == full["agents_failing"] else "the literal sweep"

    def team(r):
        return (f"median over runs of each run's median **{full[f'team_{r}_median']:.3f}** (runs "
                f"{full[f'team_{r}_min']:.3f}–{full[f'team_{r}_max']:.3f}), largest at any sampled step "
                f"{full[f'team_{r}_largest']:.3f}")
    lines = ["| | measured |", "| --- | --- |",
             f"| runs where the literal Theorem 1 fails for some agent | **{lit['runs_failing']} of {lit['runs']}** "
             f"({agents}; {same}) |",
             f"| agent-steps where it fails, every 100th step | **{lit['grid_violations']} of {lit['grid_rows']} "
             f"({100 * lit['grid_share']:.1f} %)** (per run {100 * lit['grid_share_min']:.0f}–"
             f"{100 * lit['grid_share_max']:.0f} %, median {100 * lit['grid_share_median']:.0f} %) |",
             f"| every traced row (the grid, each series' last step and T) | {lit['literal_violations']} of "
             f"{lit['literal_rows']} ({100 * lit['literal_share']:.0f} %); the every-300th-step sweep "
             f"{full['literal_violations']} of {full['literal_rows']} ({100 * full['literal_share']:.0f} %) |",
             f"| largest certified excess W − W_UB | {max(lit['largest_excess'], full['largest_excess']):.1f} |",
             f"| team bound / W, `assumption1` | {team('assumption1')} |",
             f"| team bound / W, `empirical` | {team('empirical')} |",
             f"| team bound violations | {full['team_assumption1_violations'] + full['team_empirical_violations']} "
             "(consistency check: the bound is a feasible plan's cost) |"]
    caption = (f"`otbench.bound.statistics.sweep_statistics` (`python benchmarks/bound_trace_sweep_stats.py DIR/results.parquet`) "
               f"of `results/bound_trace_100_literal/results.parquet`, {lit_cmd}, and of "
               f"`results/bound_trace_100/results.parquet`, {full_cmd}:")
    return caption + "\n\n" + "\n".join(lines)


def _dur(seconds: float) -> str:
    """A time with three significant figures in µs, ms or s."""
    for unit, scale in (("µs", 1e-6), ("ms", 1e-3)):
        if seconds < 1000 * scale:
            return f"{_g(seconds / scale)} {unit}"
    return f"{_g(seconds)} s"


def _steplp_cell(g) -> str:
    """One solver's cell at one size: the median time of its measured rows, or why there is none."""
    ok = g[g["status"] == "optimal"]
    failed = int((g["status"] == "failed").sum())
    if len(ok):
        cell = _dur(ok["seconds"].median()) + (f" ({len(ok)} call{'s' if len(ok) > 1 else ''})" if len(ok) < 3 else "")
        return cell + (f" ({failed} of {len(g) - int((g['status'] == 'skipped').sum())} failed)" if failed else "")
    status = g["status"].value_counts().index[0]
    if status == "timeout" or "timeout" in set(g["status"]):
        return f"timeout (> {g['time_limit'].iloc[0]:g} s)"
    if status == "failed":
        return f"failed ({g.loc[g['status'] == 'failed', 'message'].iloc[0].split(':')[0]})"
    return status


def steplp(root: Path = ROOT) -> str:
    """The per-step LP bench (``otbench bench steplp``), from ``results/bench/steplp/steplp.parquet``.

    Per solver: the median time of its measured calls at N = 1,600 and N = 100,000 (or why none was measured),
    the fitted slope of log time on log N over its largest three measured sizes
    (:func:`otbench.bench.slopes.fit_slopes`), and its answers against greedy's (``gap``).
    """
    import pandas as pd

    from otbench.bench.slopes import fit_slopes

    t = pd.read_parquet(root / "results" / "bench" / "steplp" / "steplp.parquet")
    slopes = fit_slopes(t, tail=3).set_index("solver")
    top = int(t["size"].max())
    order = t[t["size"] == 1600].groupby("solver")["seconds"].median().sort_values().index
    lines = ["| solver | N = 1,600 (the paper's) | N = 100,000 | slope (largest 3 sizes measured) | answers |",
             "| --- | ---: | ---: | ---: | --- |"]
    for solver in order:
        g = t[t["solver"] == solver]
        s = slopes.loc[solver]
        slope = "" if pd.isna(s["slope"]) else f"{s['slope']:.2f}" + (
            "" if s["size_max"] == top else f" ({int(s['size_min']):,} … {int(s['size_max']):,})")
        measured = g[g["status"].isin(("optimal", "failed", "timeout"))]
        failed = int((measured["status"] == "failed").sum())
        if set(g["status"]) == {"unavailable"}:
            answers, slope = "", ""
        elif solver == "greedy":
            answers = "the reference"
        elif failed == 0 and (ok := measured[measured["status"] == "optimal"])["gap"].abs().le(ok["tolerance"]).all():
            answers = "all = greedy"
        else:
            answers = f"{failed} of {len(measured)} failed, gap ≤ {100 * measured['gap'].max():.2f} %"
        lines.append(f"| `{solver}` | {_steplp_cell(g[g['size'] == 1600])} | {_steplp_cell(g[g['size'] == top])} | "
                     f"{slope} | {answers} |")
    first = t.iloc[0]
    caption = (f"`{first['command']}` (`results/bench/steplp/steplp.parquet`: run `{first['run_id']}`, "
               f"{first['timestamp'][:10]}, commit {first['git_commit']}, on {first['cpu']}, {first['n_cores']} cores, "
               f"affinity {first['cpu_affinity']}, python {first['python']}, numpy {first['numpy']}, scipy {first['scipy']}; "
               f"time limit {first['time_limit']:g} s a call, cell budget {first['cell_budget']:g} s), median of the "
               "measured calls (4 instances × 5 repeats, fewer where the cell budget ran out):")
    return caption + "\n\n" + "\n".join(lines)


# ---- LEMON (docs/transport.md) ----------------------------------------------------------------------------------


def _lemon_parts(text: str) -> dict[str, list[dict]]:
    """The rows of each part of ``bench_lemon.txt`` (``solvers``, ``solvers (sqeuclidean)``, ``shortlist``, ``warm``)."""
    parts: dict[str, list[dict]] = {}
    current = None
    header: list[str] = []
    for line in text.splitlines():
        m = re.match(r"# part ([\w ()]+?):", line)
        if m:
            current, header = m.group(1), []
            parts[current] = []
            continue
        if current is None or not line.strip() or line.startswith("#"):
            continue
        if not header:
            header = line.split()
            continue
        if current == "warm":
            cells = line.split()
            parts[current].append(dict(zip(header, cells)))
            continue
        m = re.match(r"^(\S+)\s+(?:(\d+)\s+(\d+)\s+)?(.+?)\s{2,}([\d.]+) (\S+)\s+(\S+)\s+(.*)$", line)
        if m:
            inst, n, mm, solver, sec, status, gap, rest = m.groups()
            parts[current].append({"instance": inst, "solver": solver.strip(), "seconds": float(sec), "status": status,
                                   "gap": _num(gap), "rest": rest.split()})
    return parts


def _lemon_group(instance: str) -> str:
    fam = instance.split("/")
    return f"DOTmark-style {fam[2][1:]}² ({{k}} classes)" if fam[0] == "dotmark" else f"uniform {fam[1].split('-')[0][1:]}²"


def _range(values: list[float]) -> str:
    return f"{min(values):.2f}" if len(values) == 1 else f"{_median(values):.2f} ({min(values):.2f}–{max(values):.2f})"


def lemon(root: Path = ROOT) -> str:
    """LEMON's solvers against POT's, from ``results/transport/bench_lemon.txt`` (``benchmarks/bench_lemon.py``).

    Per part (W1, W2²) and group of instances: each solver's time over ``ot.emd2``'s on the same instance
    (median and range over the group's instances), and the largest certified relative gap of LEMON's rows.
    """
    text = (root / "results" / "transport" / "bench_lemon.txt").read_text()
    parts = _lemon_parts(text)
    solvers = ("lemon-simplex", "lemon-costscaling", "emd", "emd-shortlist")
    lines = ["| cost | instances | " + " | ".join(f"`{s}` / `ot.emd2`" for s in solvers) + " | largest gap, LEMON |",
             "| --- | --- | " + " | ".join("---" for _ in solvers) + " | --- |"]
    for part, cost in (("solvers", "W1"), ("solvers (sqeuclidean)", "W2²")):
        rows = parts.get(part, [])
        groups: dict[str, list[dict]] = {}
        for r in rows:
            groups.setdefault(_lemon_group(r["instance"]), []).append(r)
        for group, g in groups.items():
            base = {r["instance"]: r["seconds"] for r in g if r["solver"].startswith("ot.emd2")}
            cells = []
            for s in solvers:
                ratios = [r["seconds"] / base[r["instance"]] for r in g if r["solver"] == s and r["instance"] in base]
                cells.append(_range(ratios) if ratios else "not run")
            gaps = [r["gap"] for r in g if r["solver"].startswith("lemon")]
            k = len(base)
            lines.append(f"| {cost} | {group.format(k=k)} | " + " | ".join(cells) + f" | {max(gaps):.1e} |")
    when = re.search(r"^# run (\S+ [\d:-]+ UTC)", text, re.M)
    versions = re.search(r"^# .*?(pylmcf [^,]+, POT [^,]+, numpy [^)]+)\)", text, re.M)
    if when is None or versions is None:
        raise ValueError("results/transport/bench_lemon.txt: no '# run DATE UTC' or '(... pylmcf V, POT V, numpy V)' header")
    caption = (f"`benchmarks/bench_lemon.py solvers` and `... solvers --cost sqeuclidean --classes-64` "
               f"(`results/transport/bench_lemon.txt`: run {when.group(1)}, {versions.group(1)}, one thread, on this "
               "project's 2-core machine shared with other work, parts partly concurrent: compare within a part; "
               "medians of 3 wall times; the file records no commit):")
    return caption + "\n\n" + "\n".join(lines)


def lemon_shortlist(root: Path = ROOT) -> str:
    """``lemon-shortlist`` against ``emd-shortlist`` and LEMON's warm restart, from ``results/transport/bench_lemon.txt``.

    The ``shortlist`` part: per instance, ``emd-shortlist``'s time and rounds, and ``lemon-shortlist``'s time over
    it rebuilt each round (``warm_start=False``, the default) and on its warm pool graph; the ``warm`` part: one
    target point moved per step, the warm LEMON restart against a cold ``ot.emd2``; the ``memory`` lines: peak
    resident bytes per pair.
    """
    text = (root / "results" / "transport" / "bench_lemon.txt").read_text()
    parts = _lemon_parts(text)
    lines = ["| instance | `emd-shortlist` (rounds) | `lemon-shortlist` rebuilt each round / `emd-shortlist` "
             "| `lemon-shortlist` on its warm pool graph / `emd-shortlist` |", "| --- | --- | --- | --- |"]
    rows = parts.get("shortlist", [])
    for inst in dict.fromkeys(r["instance"] for r in rows):
        g = {r["solver"]: r for r in rows if r["instance"] == inst}
        ref = g["emd-shortlist"]
        cold = g.get("lemon-shortlist warm_start=False")
        warm = g.get("lemon-shortlist warm_start=True") or g.get("lemon-shortlist")  # (older files: no label)
        lines.append(f"| {inst} | {_secs(ref['seconds'])} ({ref['rest'][0]}) | "
                     f"{cold['seconds'] / ref['seconds']:.2f} | {warm['seconds'] / ref['seconds']:.2f} |")
    for w in parts.get("warm", []):
        lines.append(f"| warm restart after one target point moves, uniform {w['n']}² | `ot.emd2` cold "
                     f"{_secs(float(w['ot.emd2']))} a step | LEMON cold {_secs(float(w['cold_lemon']))} | "
                     f"LEMON warm {_secs(float(w['warm_lemon']))} ({float(w['emd2/warm']):.1f}× faster than `ot.emd2`; "
                     f"same cost: {w['same_cost']}) |")
    for solver, b in re.findall(r"part memory: (\S+) uniform 3000 x 3000: .*?: ([\d.]+) B per pair", text):
        lines.append(f"| peak memory, dense 3000², `{solver}` | {b} B per pair | | |")
    rerun = re.search(r"# the shortlist part was re-run alone on (\S+) .*?at commit (\w+)", text)
    when = (f"the shortlist rows re-run alone on {rerun.group(1)} at {rerun.group(2)} on an idle core, the rest "
            "from the run above" if rerun else "same run as above")
    caption = ("`benchmarks/bench_lemon.py shortlist`, `warm` and `memory --n 3000` (`results/transport/bench_lemon.txt`, "
               f"{when}; medians of 3 wall times, the gaps certified):")
    return caption + "\n\n" + "\n".join(lines)


# ---- transport at scale (docs/transport.md) ---------------------------------------------------------------------

#: What each cell of ``benchmarks/bench_transport_scale.py`` solves (the script's ``--only`` names).
_SCALE_CELLS = {
    "paper-assumption1-t250": "paper preset, Assumption-1 measure at t = 250",
    "paper-assumption1-t1000": "paper preset, Assumption-1 measure at t = 1000 (2/3 of the mass on one point)",
    "paper-uniform-3000": "uniform clouds",
    "uniform-1e4": "uniform clouds",
    "gmm-1600": "GMM clouds (the bench's `gmm` family)",
    "gmm-10000": "GMM clouds (the bench's `gmm` family)",
    "large-assumption1": "`large` preset map (10^5 samples) against agent 0's trajectory, Assumption-1 reading",
    "large-uniform": "the same trajectory with uniform masses",
    "large-uniform-sub4": "the uniform trajectory reading thinned (every 4th point, the first 25 000 samples)",
}


def _scale_file(path: Path) -> tuple[dict, list[dict]]:
    """The header (``command``, ``machine``) and solve rows of a ``bench_transport_scale.py`` output."""
    text = path.read_text()
    head = {"command": "", "machine": ""}
    first = text.splitlines()[0]
    if first.startswith("# "):
        head["command"] = first[2:]
    m = re.search(r"^machine: (.+)$", text, re.M)
    head["machine"] = m.group(1) if m else ""
    rows = []
    cols = None
    for line in text.splitlines():
        if line.startswith("cell "):
            cols = line.split()
            continue
        m = re.match(r"^(\S+)\s+(\S+)\s+(\d+)x(\d+) (\w+)\s+([\d.]+)\s+(\S+)\s+([\d.]+)\s+([\d.]+)\s+([\d.]+)(?:\s+([\d.]+))?\s+(\{.*\})$",
                     line)
        if cols and m:
            cell, solver, n, mm, status, w, gap, t, a, b, c, info = m.groups()
            cpu, cert, peak = (a, b, c) if c is not None else (None, a, b)
            rows.append({"cell": cell, "solver": solver, "n": int(n), "m": int(mm), "status": status, "W": float(w),
                         "gap": float(gap), "time": float(t), "cpu": None if cpu is None else float(cpu),
                         "peak": int(float(peak)), "info": info})
    return head, rows


def _info(row: dict) -> str:
    rounds = re.search(r"'rounds': (\d+)", row["info"])
    arcs = re.search(r"'arcs': (\d+)", row["info"])
    parts = [f"{rounds.group(1)} rounds"] if rounds else []
    if arcs:
        a = int(arcs.group(1))
        parts.append(f"{a / 1e6:.1f}M arcs" if a >= 1e6 else f"{a / 1e3:.0f}k arcs")
    return ", ".join(parts)


def transport_scale(root: Path = ROOT) -> str:
    """Exact solves at scale, from ``results/transport/bench_transport_scale_warm.txt`` (and its cold-round twin
    ``bench_transport_scale.txt``) and ``bench_transport_1e5.txt``: one row per solve."""
    folder = root / "results" / "transport"
    head, rows = _scale_file(folder / "bench_transport_scale_warm.txt")
    _, cold = _scale_file(folder / "bench_transport_scale.txt")
    cold_t = {(r["cell"], r["solver"]): r["time"] for r in cold}
    lines = ["| problem | solver | n × m | status (certified relative gap) | time (cold rounds, `bench_transport_scale.txt`) "
             "| peak RSS | shortlist |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        c = cold_t.get((r["cell"], r["solver"]))
        t = _secs(r["time"]) + (f" ({_secs(c)})" if c is not None and r["solver"] != "emd" else "")
        lines.append(f"| {_SCALE_CELLS.get(r['cell'], r['cell'])} | `{r['solver']}` | {r['n']} × {r['m']} | "
                     f"{r['status']} ({r['gap']:.1e}) | {t} | {r['peak']} MB | {_info(r)} |".replace("e-0", "e-"))
    e5 = (folder / "bench_transport_1e5.txt").read_text()
    m = re.search(r"^uniform clouds (\d+) x (\d+), (\S+) init=(\w+), budget (\d+) s: status (\w+), W = (\S+), certified gap "
                  r"(\S+), solve ([\d.]+) s .*?peak RSS (\d+) MB, (\{.*?\})", e5, re.M)
    if m is None:
        raise ValueError("results/transport/bench_transport_1e5.txt: no 'uniform clouds N x M, ... solve S s' line")
    n, mm, solver, init, budget, status, _w, gap, sec, peak, info = m.groups()
    row = {"info": info}
    lines.append(f"| uniform clouds (`bench_transport_1e5.py uniform --budget {budget}`) | `{solver}` | {n} × {mm} | "
                 f"{status} ({float(gap):.1e}) | {_secs(float(sec))} | {peak} MB | {_info(row)} |".replace("e-0", "e-"))
    def run_of(line: str) -> str:
        m = re.match(r"# (.+?), commit (\w+).*?, run ([\dT:Z-]+)", line)
        if m is None:
            raise ValueError(f"results/transport: header {line[:60]!r} is not '# COMMAND, commit C ..., run DATE'")
        return f"`{m.group(1)}`, commit {m.group(2)}, {m.group(3)}"
    caption = (f"{run_of(head['command'] and '# ' + head['command'])} (`results/transport/bench_transport_scale_warm.txt`; "
               f"{head['machine'].split(', commit')[0]}) and {run_of(e5.splitlines()[0])} "
               "(`results/transport/bench_transport_1e5.txt`); each cell in its own child process after a warm-up, "
               "peak RSS from `getrusage`:")
    return caption + "\n\n" + "\n".join(lines)


def transport_multiscale(root: Path = ROOT) -> str:
    """The kNN against the multiscale first shortlist (``init="multiscale"``, the ``:ms`` rows) and dense ``emd``, from
    ``results/transport/bench_transport_scale_multiscale.txt`` and ``bench_transport_scale_sub4.txt``.

    CPU seconds where the file has them (the job got part of a shared core), else wall seconds.
    """
    folder = root / "results" / "transport"
    lines = ["| problem | n × m | `emd-shortlist` `knn` (default) | `emd-shortlist` `multiscale` | dense `emd` |",
             "| --- | --- | --- | --- | --- |"]
    heads = []
    for name in ("bench_transport_scale_multiscale.txt", "bench_transport_scale_sub4.txt"):
        head, rows = _scale_file(folder / name)
        heads.append(f"`{name}`: {head['machine']}")
        for cell in dict.fromkeys(r["cell"] for r in rows):
            g = {r["solver"]: r for r in rows if r["cell"] == cell}

            def cell_text(r):
                if r is None:
                    return "not run"
                t = f"{r['cpu']:.3g} s CPU" if r["cpu"] is not None else f"{r['time']:.0f} s wall"
                extra = [] if r["status"] == "optimal" else [f"{r['status']}, gap {r['gap']:.1e}".replace("e-0", "e-")]
                return ", ".join([t, *extra, *([_info(r)] if _info(r) else []), f"{r['peak']} MB"])
            any_row = next(iter(g.values()))
            lines.append(f"| {_SCALE_CELLS.get(cell, cell)} | {any_row['n']} × {any_row['m']} | "
                         f"{cell_text(g.get('emd-shortlist'))} | {cell_text(g.get('emd-shortlist:ms'))} | "
                         f"{cell_text(g.get('emd'))} |")
    caption = ("`taskset -c 1 python benchmarks/bench_transport_scale.py --only paper gmm --multiscale --repeats 3` and "
               "`... --only large-uniform-sub4 --multiscale --uniform-budget 420` (" + "; ".join(heads) +
               "; the files record no date; every value certified, equal to dense `emd` where both ran):")
    return caption + "\n\n" + "\n".join(lines)


TABLES = {"startup": startup, "rcomm": rcomm, "engine_ab": engine_ab, "planner": planner, "scale": scale,
          "transport": transport, "entropic": entropic, "dotmark": dotmark, "dotmark128": dotmark128,
          "dotmark64_w1": dotmark64_w1, "dotmark128_w1": dotmark128_w1, "dotmark256": dotmark256, "dotmark_grid": dotmark_grid,
          "dotmark_grid_large": dotmark_grid_large,
          "paper_seeds": paper_seeds, "steplp": steplp, "validate_bound": validate_bound,
          "bound_trace_paper": bound_trace_paper, "bound_trace_100": bound_trace_100,
          "compare_full": compare_full, "compare_full_paired": compare_full_paired,
          "compare_full_along": compare_full_along, "compare_reduced": compare_reduced, "step_cost": step_cost,
          "lemon": lemon, "lemon_shortlist": lemon_shortlist, "transport_scale": transport_scale,
          "transport_multiscale": transport_multiscale}
#: The docs pages that hold the tables, each between ``<!-- table: NAME -->`` and ``<!-- /table -->``.
PAGES = ("docs/results-engine.md", "docs/results-compare.md", "docs/transport.md", "docs/transport-families.md")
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
