"""Reproduce every thesis experiment and write one report.

    drake-osc reproduce [--quick] [--out DIR] [--only NAME ...] [--jobs N]
                        [--seeds N] [--no-plots] [--report-only]

runs each experiment of drake_osc.thesis.registry.EXPERIMENTS, in its
order, into DIR/<experiment>/, plots every run directory
DIR/<experiment>/runs/<label>/ (drake_osc.viz.plotting, PNGs beside the run's
log), then writes

  DIR/results.md     when (UTC), the command, quick or full, the git commit;
                     a summary (status and wall time per experiment); the
                     "Claims" table (experiment, claim, thesis, simulation,
                     confirmed?, verdict: the three levels of
                     thesis.verdicts where the experiment gives them,
                     over seeds: the statistics of --seeds N); per
                     experiment, its figures and its own results.md;
  DIR/reproduce.json the same in machine-readable form.

Claims are read from each experiment's results.json, generically: a "claims"
list of {"claim", "thesis", "simulation", "confirmed"} if the experiment gives
one (the preferred form); otherwise every boolean whose key contains
"confirmed" (at any depth), and every top-level boolean except "quick", with
the values of sibling keys containing "thesis" / "simulation" as the
thesis / simulation columns.

`--jobs N` runs the experiments on the sweep engine (drake_osc.run.engine:
a LocalCluster of N processes on 127.0.0.1); `--scheduler ADDRESS` on an
existing Dask cluster (tcp:// or tls:// only), each experiment a task whose
report files come back to DIR (its runs' logs stay on the worker's disk). `--seeds N` (N > 1) also runs
the tracking and friction comparison claims over N uncertainty seeds
(thesis.seeds, into DIR/seeds/, resumable) and adds their fraction of
seeds, Wilson interval, ratio percentiles and verdict to the claims table.

An experiment that raises is reported (status "error", the traceback in
DIR/<experiment>/error.txt) and the others still run; the command then exits
with code 1. A claim that is not confirmed is a result, not an error.
SIGINT/SIGTERM (with --jobs too: engine module doc) ends the schedule: the
experiment running is "interrupted" (its run in progress written as such),
those not started are "not run", the report is written from what finished,
and the command exits 130/143; the same command reuses the finished runs.
`--quick` runs each experiment's quick mode (short runs, marked as such in the
report: not the numbers to compare with the thesis).
"""

import datetime
import inspect
import json
import os
import platform
import re
import shlex
import sys
import time
import traceback

from drake_osc.common.files import marked_block, replace_marked_block
from drake_osc.common.provenance import provenance, read_provenance
from drake_osc.run.engine import Engine, TaskNotStarted
from drake_osc.thesis.presets import register_tracking_maxima

REPORT = "results.md"
SUMMARY = "reproduce.json"
SEEDS_DIR = "seeds"  # reproduce --seeds N: thesis.seeds' outputs
# The statuses of a stop request (SIGINT/SIGTERM): the experiment that was
# running, and those it kept from starting. Neither is a failure; their
# finished runs stay in out_dir/<name>/runs/ and are reused by the next call.
INTERRUPTED = "interrupted"
NOT_RUN = "not run"


# ---------------------------------------------------------------------------
# The registry.
# ---------------------------------------------------------------------------

def experiments():
    """The registry {name: entry function}, in report order
    (drake_osc.thesis.registry.EXPERIMENTS). Imported when first asked
    for: importing this module does not import the experiments (nor Drake)."""
    from drake_osc.thesis import registry

    return registry.EXPERIMENTS


# ---------------------------------------------------------------------------
# Running.
# ---------------------------------------------------------------------------

def _stderr_progress(name):
    def progress(text):
        print(f"drake-osc: [{name}] {text}", file=sys.stderr, flush=True)
    return progress


def run_dirs(experiment_dir):
    """The run directories of an experiment (runs/<label>/ with a log.npz)."""
    runs = os.path.join(experiment_dir, "runs")
    if not os.path.isdir(runs):
        return []
    return [os.path.join(runs, label) for label in sorted(os.listdir(runs))
            if os.path.isfile(os.path.join(runs, label, "log.npz"))
            and os.path.isfile(os.path.join(runs, label, "metrics.json"))]


def plot_experiment(experiment_dir, progress=None):
    """Plots every run of an experiment; returns ({label: [figure paths
    relative to experiment_dir]}, [notes])."""
    from drake_osc.viz import plotting

    register_tracking_maxima()  # the thesis' tables, dashed
    figures, notes = {}, []
    for run_dir in run_dirs(experiment_dir):
        label = os.path.basename(run_dir)
        try:
            data = plotting.run_data(run_dir, name=label)
            paths = plotting.plot_run(data, run_dir)
            notes += [f"{label}: {n}" for n in data.notes]
        except Exception as e:  # noqa: BLE001 (a figure must not sink the report)
            paths = []
            notes.append(f"{label}: figures failed ({type(e).__name__}: {e})")
        figures[label] = [os.path.relpath(p, experiment_dir) for p in paths]
        if progress:
            progress(f"plotted {label}: {len(paths)} figures")
    return figures, notes


def run_one(name, experiment_dir, *, quick, plots=True):
    """Runs (and plots) one experiment by name; returns its outcome dict."""
    registry = experiments()
    progress = _stderr_progress(name)
    outcome = {"name": name, "status": "ok", "message": "", "wall_time_s": None,
               "cpu_time_s": None, "plot_time_s": None, "figures": {},
               "plot_notes": []}
    if name not in registry:
        outcome.update(status="error", message="not registered")
        return outcome
    function = registry[name]
    outcome["module"] = function.__module__
    outcome["doc"] = (inspect.getdoc(function) or "").split("\n\n")[0].replace(
        "\n", " ")
    os.makedirs(experiment_dir, exist_ok=True)
    start, cpu_start = time.perf_counter(), time.process_time()
    from drake_osc.run.runner import RunInterrupted

    try:
        function(experiment_dir, quick=quick, progress=progress)
    except RunInterrupted as e:  # a stop request: not a failure
        outcome.update(status=INTERRUPTED, message=str(e))
    except Exception as e:  # noqa: BLE001 (reported; the others still run)
        outcome.update(status="error", message=f"{type(e).__name__}: {e}")
        with open(os.path.join(experiment_dir, "error.txt"), "w") as f:
            f.write(traceback.format_exc())
    outcome["wall_time_s"] = time.perf_counter() - start
    # CPU time of this process: what the wall time would be on an idle
    # machine (the simulation is single-threaded), whatever else runs.
    outcome["cpu_time_s"] = time.process_time() - cpu_start
    progress(f"{outcome['status']} in {outcome['wall_time_s']:.1f} s "
             f"({outcome['cpu_time_s']:.1f} s CPU)")
    if plots and outcome["status"] != INTERRUPTED:
        start = time.perf_counter()
        outcome["figures"], outcome["plot_notes"] = plot_experiment(experiment_dir)
        outcome["plot_time_s"] = time.perf_counter() - start
        progress(f"figures in {outcome['plot_time_s']:.1f} s")
    return outcome


RETURNED_FILE_BYTES = 50_000_000  # a worker returns its report files up to this


def _worker(arguments):
    """run_one on an engine's worker; the outcome also carries the
    experiment's own top-level files (results.md, results.json, its figures,
    error.txt; not runs/) as {"name": bytes}, so that an existing cluster
    whose workers have their own disks still gives this process the report
    (the runs' logs stay on the worker)."""
    name, experiment_dir, quick, plots = arguments
    outcome = run_one(name, experiment_dir, quick=quick, plots=plots)
    files = {}
    listed = os.listdir(experiment_dir) if os.path.isdir(experiment_dir) else []
    for filename in sorted(listed):
        path = os.path.join(experiment_dir, filename)
        if os.path.isfile(path) and not filename.startswith(".") and \
                os.path.getsize(path) <= RETURNED_FILE_BYTES:
            with open(path, "rb") as f:
                files[filename] = f.read()
    return dict(outcome, returned_files=files)


def _keep_returned_files(experiment_dir, outcome):
    """Writes the files a worker returned (_worker) into experiment_dir
    where they differ (on this machine's LocalCluster they are the same
    files); returns the outcome without them."""
    from drake_osc.common.files import write_atomically

    files = outcome.pop("returned_files", None) or {}
    if files:
        os.makedirs(experiment_dir, exist_ok=True)
    for filename, data in files.items():
        path = os.path.join(experiment_dir, filename)
        try:
            with open(path, "rb") as f:
                if f.read() == data:
                    continue
        except OSError:
            pass
        write_atomically(path, lambda f, data=data: f.write(data), mode="wb")
    return outcome


def reproduce(out_dir, *, quick=False, only=None, jobs=1, plots=True,
              command=None, seeds=1, scheduler=None):
    """Runs the experiments (all, or `only`) into out_dir and writes the report.
    With seeds > 1, also the comparison claims over `seeds` robots
    (thesis.seeds, into out_dir/seeds/, on `jobs` workers). With
    `scheduler` (tcp:// or tls://, engine.check_scheduler_address) the
    experiments (and the seed runs) are tasks of that existing Dask cluster
    instead of a LocalCluster of `jobs`. Returns the summary dict (also
    written to out_dir/reproduce.json)."""
    registry = experiments()
    names = list(registry)
    if only:
        unknown = [n for n in only if n not in registry]
        if unknown:
            from drake_osc.run.scenario import ScenarioError

            raise ScenarioError(f"unknown experiment {unknown[0]!r}; known: "
                                f"{', '.join(registry)}")
        names = [n for n in names if n in only]
    os.makedirs(out_dir, exist_ok=True)
    started = datetime.datetime.now(datetime.timezone.utc)
    start = time.perf_counter()
    tasks = [(n, os.path.join(out_dir, n), quick, plots) for n in names]
    engine = None
    if scheduler is not None:
        engine = Engine(scheduler=scheduler)  # checks the address
    elif jobs > 1 and len(tasks) > 1:
        engine = Engine(workers=jobs)
    if engine is not None:
        # Longest first (by the previous report's timings in out_dir, unknown
        # ones first), so that the last experiment to start is a short one.
        # On the sweep engine (drake_osc.run.engine): a LocalCluster of
        # `jobs` processes on 127.0.0.1, one experiment per task.
        previous = _previous_wall_times(out_dir)
        order = sorted(tasks, key=lambda task: -previous.get(task[0], 1e9))
        by_name = {}
        with engine:
            engine.start()
            print(f"drake-osc: reproduce: {len(order)} experiment(s) on "
                  f"{engine.description}", file=sys.stderr, flush=True)
            for index, outcome, error in engine.map(
                    _worker, [(task,) for task in order], key_prefix="experiment"):
                name = order[index][0]
                if isinstance(error, TaskNotStarted):
                    by_name[name] = _not_run(name)
                elif error is None:
                    by_name[name] = _keep_returned_files(order[index][1],
                                                         outcome)
                else:
                    by_name[name] = {"name": name, "status": "error",
                                     "message": f"{type(error).__name__}: "
                                                f"{error}"}
        outcomes = [by_name[name] for name in names]
    else:
        from drake_osc.run import runner

        outcomes = []
        for task in tasks:  # a stop request ends the schedule
            outcomes.append(_not_run(task[0]) if runner.stop_requested()
                            else _keep_returned_files(task[1], _worker(task)))
    if seeds > 1 and not any(o["status"] in (INTERRUPTED, NOT_RUN)
                             for o in outcomes):
        from drake_osc.thesis.seeds import seed_statistics

        seed_statistics(os.path.join(out_dir, SEEDS_DIR), seeds=seeds, quick=quick,
                        experiments=names,
                        workers=None if scheduler else jobs, scheduler=scheduler,
                        say=_stderr_progress("seeds"))
    header = run_header(quick=quick, command=command or _default_command(
        out_dir, quick, only, jobs, plots, seeds, scheduler), started=started,
        wall_time_s=time.perf_counter() - start, jobs=jobs)
    header["seeds"] = seeds
    header["scheduler"] = scheduler
    return write_report(out_dir, outcomes, header=header)


def _not_run(name):
    return {"name": name, "status": NOT_RUN,
            "message": "not started: the command was interrupted before"}


def interrupted_names(summary):
    """(interrupted, not run): the experiments of a reproduce summary that a
    stop request interrupted, and those it kept from starting."""
    return ([e["name"] for e in summary["experiments"]
             if e["status"] == INTERRUPTED],
            [e["name"] for e in summary["experiments"]
             if e["status"] == NOT_RUN])


def _previous_wall_times(out_dir):
    previous = _read_json(os.path.join(out_dir, SUMMARY)) or {}
    return {e["name"]: e.get("wall_time_s") or 0.0
            for e in previous.get("experiments", []) if "name" in e}


def _default_command(out_dir, quick, only, jobs, plots, seeds=1,
                     scheduler=None):
    words = ["drake-osc", "reproduce"] + (["--quick"] if quick else []) + \
        ["--out", out_dir]
    for name in only or []:
        words += ["--only", name]
    if jobs != 1:
        words += ["--jobs", str(jobs)]
    if not plots:
        words.append("--no-plots")
    if seeds != 1:
        words += ["--seeds", str(seeds)]
    if scheduler is not None:
        words += ["--scheduler", scheduler]
    return shlex.join(words)


# ---------------------------------------------------------------------------
# Provenance.
# ---------------------------------------------------------------------------

def run_header(*, quick, command, started=None, wall_time_s=None, jobs=1):
    """The provenance block of a report, as a dict."""
    started = started or datetime.datetime.now(datetime.timezone.utc)
    # The code this process loaded (its runs' provenance), not the checkout
    # as it is when the report is written.
    record = provenance()
    commit, dirty = record["git_commit"], record["git_dirty"]
    try:
        from importlib.metadata import version
        drake_version = version("drake")
    except Exception:  # noqa: BLE001 (provenance only)
        drake_version = None
    return {
        "date_utc": started.strftime("%Y-%m-%d %H:%M:%S UTC"),
        "command": command,
        "mode": "quick" if quick else "full",
        "git_commit": commit,
        "git_dirty": dirty,
        "drake": drake_version,
        "python": platform.python_version(),
        "cpus": os.cpu_count(),
        "jobs": jobs,
        "wall_time_s": wall_time_s,
        "load_average": _load_average(),
    }


def _load_average():
    """The 1/5/15-min load averages (timings on a busy machine are longer)."""
    try:
        return " ".join(f"{v:.1f}" for v in os.getloadavg())
    except (AttributeError, OSError):
        return None


# ---------------------------------------------------------------------------
# Claims.
# ---------------------------------------------------------------------------

def _humanize(parts):
    words = []
    for part in parts:
        text = str(part).replace("_confirmed", "").replace("confirmed_", "")
        text = text.replace("confirmed", "").replace("_", " ").strip()
        if text:
            words.append(text)
    return " › ".join(words) or "claim"


def format_value(value, digits=3):
    """A compact text for a thesis/simulation value (number, range, list)."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        return f"{value:.{digits}g}"
    if isinstance(value, str):
        return value
    if isinstance(value, (list, tuple)):
        numbers = [v for v in value if isinstance(v, (int, float))
                   and not isinstance(v, bool)]
        if len(numbers) == len(value) and numbers:
            if len(numbers) <= 3:
                return ", ".join(format_value(v, digits) for v in numbers)
            return (f"{format_value(min(numbers), digits)}–"
                    f"{format_value(max(numbers), digits)} "
                    f"({len(numbers)} values)")
        return ", ".join(format_value(v, digits) for v in value)
    if isinstance(value, dict):
        return "; ".join(f"{k}: {format_value(v, digits)}" for k, v in
                         value.items())
    return str(value)


def _sibling(node, words):
    """The most compact sibling value whose key contains the first of `words`
    that any key contains."""
    for word in words:
        candidates = [(key, value) for key, value in node.items()
                      if word in str(key).lower() and not isinstance(value, bool)]
        if candidates:
            break
    else:
        return "—"
    candidates.sort(key=lambda kv: (isinstance(kv[1], dict), len(json.dumps(
        kv[1], default=str))))
    key, value = candidates[0]
    text = format_value(value)
    bare = str(key).lower().replace(word, "").strip("_")
    return f"{bare.replace('_', ' ')} {text}" if bare else text


THESIS_WORDS = ("thesis",)
SIMULATION_WORDS = ("simulation", "sim", "measured", "ratio")


def _stem(key, words):
    """key without the first of `words` it contains, e.g. ratio_thesis ->
    ratio_; None if it contains none."""
    lower = str(key).lower()
    for word in words:
        if word in lower:
            return lower.replace(word, "", 1).strip("_")
    return None


def _thesis_and_simulation(node):
    """(thesis, simulation) texts for a claim from its sibling keys: a matched
    pair first (ratio_thesis / ratio_simulation, axes_smaller_thesis /
    axes_smaller_sim; "ratio" pairs preferred), else each on its own."""
    thesis = {_stem(k, THESIS_WORDS): k for k, v in node.items()
              if _stem(k, THESIS_WORDS) is not None and not isinstance(v, bool)}
    simulation = {_stem(k, SIMULATION_WORDS[:2]): k for k, v in node.items()
                  if _stem(k, SIMULATION_WORDS[:2]) is not None
                  and not isinstance(v, bool)}
    pairs = [stem for stem in thesis if stem in simulation
             and not isinstance(node[thesis[stem]], dict)]
    if pairs:
        stem = min(pairs, key=lambda s: ("ratio" not in s, len(s)))
        prefix = f"{stem.replace('_', ' ')} " if stem else ""
        return (prefix + format_value(node[thesis[stem]]),
                prefix + format_value(node[simulation[stem]]))
    return _sibling(node, THESIS_WORDS), _sibling(node, SIMULATION_WORDS)


def _as_bool(value):
    if isinstance(value, bool):
        return value
    if isinstance(value, str) and value.lower() in ("yes", "true", "confirmed"):
        return True
    if isinstance(value, str) and value.lower() in ("no", "false",
                                                    "not confirmed"):
        return False
    return None


def extract_claims(summary, default_label="claim"):
    """[{"claim", "thesis", "simulation", "confirmed"}] of a results.json;
    default_label names a top-level "confirmed" (the experiment's claim)."""
    if not isinstance(summary, dict):
        return []
    explicit = summary.get("claims")
    if isinstance(explicit, list):
        claims = []
        for i, item in enumerate(explicit):
            if not isinstance(item, dict):
                continue
            text = (item.get("claim") or item.get("name")
                    or item.get("description") or f"claim {i + 1}")
            claims.append({
                "claim": str(text),
                "thesis": format_value(item.get("thesis")),
                "simulation": format_value(item.get("simulation")),
                "confirmed": _as_bool(item.get("confirmed")),
                # the claim's id and three-level verdict, when it has them
                **{key: item[key] for key in ("id", "verdict") if item.get(key)},
            })
        return claims
    claims = []

    def walk(node, path):
        if isinstance(node, dict):
            for key, value in node.items():
                lower = str(key).lower()
                if isinstance(value, bool):
                    if "confirmed" in lower or (not path and lower != "quick"):
                        label = _humanize(path + [key])
                        thesis, simulation = _thesis_and_simulation(node)
                        claims.append({
                            "claim": default_label if label == "claim" else label,
                            "thesis": thesis,
                            "simulation": simulation,
                            "confirmed": value,
                            **({"verdict": node["verdict"]} if isinstance(
                                node.get("verdict"), str) else {}),
                        })
                elif isinstance(value, (dict, list)):
                    walk(value, path + [key])
        elif isinstance(node, list):
            for i, item in enumerate(node):
                walk(item, path + [str(i)])

    walk(summary, [])
    return claims


# ---------------------------------------------------------------------------
# The report.
# ---------------------------------------------------------------------------

def _read(path):
    try:
        with open(path, encoding="utf-8") as f:
            return f.read()
    except OSError:
        return None


def _read_json(path):
    text = _read(path)
    if text is None:
        return None
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return None


# **confirmed**, **not confirmed**, and the three levels of
# thesis.verdicts (**confirmed, within ...**, **direction confirmed, ...**).
_VERDICT = re.compile(r"\*\*(not |direction )?confirmed[^*]*\*\*", re.IGNORECASE)


def stated_verdicts(markdown):
    """The prose lines of a report that state a verdict (**confirmed** or
    **not confirmed**), table rows and headings left out."""
    return [line.strip() for line in markdown.splitlines()
            if _VERDICT.search(line) and not line.lstrip().startswith(("|", "#"))]


def _demote(markdown, levels=2):
    """The experiment's own report with its headings `levels` deeper."""
    lines, fenced = [], False
    for line in markdown.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        if not fenced and line.startswith("#"):
            line = "#" * levels + line
        lines.append(line)
    return "\n".join(lines)


def _cell(text):
    return str(text).replace("|", "\\|").replace("\n", " ")


def _confirmed_text(value):
    return {True: "yes", False: "**no**", None: "?"}[value]


def _verdict_text(claim):
    """A claim's verdict: its three-level one (thesis.verdicts) if the
    experiment gave it, else confirmed / not confirmed."""
    if claim.get("verdict"):
        return claim["verdict"]
    return {True: "confirmed", False: "not confirmed", None: "?"}[claim["confirmed"]]


def _seed_claims(out_dir, header):
    """{(experiment, claim id): seed statistics} of out_dir/seeds/results.json
    (thesis.seeds) when the header's run had --seeds > 1, else {}."""
    if (header.get("seeds") or 1) <= 1:
        return {}
    results = _read_json(os.path.join(out_dir, SEEDS_DIR, "results.json")) or {}
    return {(c.get("experiment"), c.get("id")): c
            for c in results.get("claims", []) if isinstance(c, dict)}


def _shorten(text, limit=100):
    text = str(text)
    return text if len(text) <= limit else text[:limit - 1] + "…"


def _seconds(value):
    return "—" if value is None else f"{value:.1f} s"


FIGURE_TITLES = {
    "tracking_errors.png": "tracking errors",
    "velocities_observed_vs_filtered.png": "observed vs filtered velocities",
    "pseudo_velocity_errors.png": "pseudo-velocity errors",
    "velocity_estimate_errors.png": "velocity vs truth",
    "friction_coefficients.png": "friction coefficients",
    "contact_force.png": "contact force",
}


def run_commits(experiment_dir):
    """{commit: number of runs} of the runs in experiment_dir/runs/, by the
    commit each was made at (its provenance.json; "unknown" without one,
    "+dirty" marks uncommitted changes): a reused run may be older than the
    report's commit."""
    counts = {}
    runs_dir = os.path.join(experiment_dir, "runs")
    if not os.path.isdir(runs_dir):
        return counts
    for label in sorted(os.listdir(runs_dir)):
        record = read_provenance(os.path.join(runs_dir, label))
        commit = ((record or {}).get("git_commit") or "unknown")[:12]
        if (record or {}).get("git_dirty"):
            commit += "+dirty"
        counts[commit] = counts.get(commit, 0) + 1
    return counts


def write_report(out_dir, outcomes, *, header, import_errors=None):
    """Writes out_dir/results.md and out_dir/reproduce.json from the outcomes
    (dicts as run_one returns; only "name" is required) and the files each
    experiment wrote in out_dir/<name>/. Returns the summary dict."""
    import_errors = import_errors or {}
    experiments = []
    for outcome in outcomes:
        name = outcome["name"]
        directory = os.path.join(out_dir, name)
        results = _read_json(os.path.join(directory, "results.json"))
        if outcome.get("status") in (INTERRUPTED, NOT_RUN):
            results = None  # a results.json there is an earlier run's
        status = outcome.get("status") or ("ok" if results is not None
                                           else "missing")
        if status == "ok" and results is None:
            status = "no results.json"
        doc = outcome.get("doc") or ""
        label = doc.split(". ")[0].rstrip(".") if doc else name
        entry = dict(outcome, status=status,
                     claims=extract_claims(results, label) if results else [],
                     quick=(results or {}).get("quick"))
        if isinstance((results or {}).get("readme"), dict):
            # what docs/RESULTS.md's generated results show of it (readme_results)
            entry["readme"] = results["readme"]
        entry["run_commits"] = run_commits(directory)
        experiments.append(entry)
    summary = {"header": header, "experiments": experiments,
               "import_errors": import_errors}

    h = header
    commit = h.get("git_commit")
    commit_text = (f"`{commit}`" + (" (with uncommitted changes)" if
                                    h.get("git_dirty") else "")
                   if commit else "unavailable (not a git checkout)")
    lines = ["# Xia (2007) reproduced in simulation", "",
             f"- Generated: {h.get('date_utc')}",
             f"- Command: `{h.get('command')}`",
             (f"- Mode: **{h.get('mode')}**" + (
                 " (each experiment's short runs: a smoke test, not the numbers "
                 "to compare with the thesis)" if h.get("mode") == "quick"
                 else "")),
             f"- Git commit: {commit_text}",
             (f"- drake {h.get('drake')}, Python {h.get('python')}, "
              f"{h.get('cpus')} CPUs, {h.get('jobs', 1)} job(s) in parallel"),
             (f"- Seeds: the comparison claims also over {h['seeds']} robots "
              f"([{SEEDS_DIR}/results.md]({SEEDS_DIR}/results.md))"
              if (h.get("seeds") or 1) > 1 else
              "- Seeds: one robot (uncertainty seed 2007; `--seeds N` for N)"),
             (f"- Wall time: {_seconds(h.get('wall_time_s'))}"
              + (f" (load average at the end: {h['load_average']})"
                 if h.get("load_average") else "")), ""]
    for module, message in import_errors.items():
        lines.append(f"- **Not loaded**: `{module}`: {_cell(message)}")
    if import_errors:
        lines.append("")

    seed_claims = _seed_claims(out_dir, header)
    for e in experiments:
        for c in e["claims"]:
            c["seeds"] = seed_claims.pop((e["name"], c.get("id")), None)
    summary["seed_only_claims"] = list(seed_claims.values())  # not in the report
    lines += ["## Summary", ""]
    lines += summary_table(experiments, lambda name: (
        f"{name}/{REPORT}" if os.path.isfile(os.path.join(out_dir, name, REPORT))
        else None), h.get("mode"))
    lines += ["", "## Claims", ""]
    lines += claims_table(experiments, summary["seed_only_claims"],
                          h.get("mode"))
    lines += ["", ("Each claim's measured figures and the thesis' values are in "
                   "the experiment's section below."), ""]
    verdicts = [(e["name"], line) for e in experiments
                for line in stated_verdicts(_read(os.path.join(
                    out_dir, e["name"], REPORT)) or "")]
    if verdicts:
        lines += ["### The verdicts as each experiment's report states them", ""]
        lines += [f"- {name}: {line}" for name, line in verdicts]
        lines.append("")

    for e in experiments:
        name = e["name"]
        lines += [f"## {name}", ""]
        if e.get("doc"):
            lines += [e["doc"], ""]
        commits = e.get("run_commits") or {}
        if commits:
            lines += ["Runs made at commit " + ", ".join(
                f"{commit} ({count})" for commit, count in commits.items())
                + ".", ""]
        if e["status"] != "ok":
            lines += [f"Status: **{e['status']}**"
                      + (f" — {e['message']}" if e.get("message") else ""), ""]
            if os.path.isfile(os.path.join(out_dir, name, "error.txt")):
                lines += [f"Traceback: [{name}/error.txt]({name}/error.txt)", ""]
        figures = e.get("figures") or {}
        if any(figures.values()):
            lines += ["| run | figures |", "|---|---|"]
            for label, paths in figures.items():
                links = " · ".join(
                    f"[{FIGURE_TITLES.get(os.path.basename(p), os.path.basename(p))}]"
                    f"({name}/{p})" for p in paths) or "—"
                lines.append(f"| {label} | {links} |")
            lines.append("")
        for note in e.get("plot_notes") or []:
            lines.append(f"- figure note: {note}")
        if e.get("plot_notes"):
            lines.append("")
        own = _read(os.path.join(out_dir, name, REPORT))
        if own:
            lines += [f"Its report, [{name}/results.md]({name}/results.md):", "",
                      _demote(own.strip()), ""]
    with open(os.path.join(out_dir, REPORT), "w", encoding="utf-8") as f:
        f.write("\n".join(lines).rstrip() + "\n")
    with open(os.path.join(out_dir, SUMMARY), "w", encoding="utf-8") as f:
        json.dump(summary, f, indent=2, default=str)
        f.write("\n")
    return summary


def summary_table(experiments, report_link, mode=None):
    """The per-experiment table (status, times, claims confirmed, report) of
    a summary's experiments; report_link(name) is the link to its report, or
    None. An experiment whose runs were quick in a report of another `mode`
    (a full one) is marked "(quick runs)"."""
    lines = [("| experiment | status | wall time | CPU time | plot time "
              "| claims confirmed | report |"), "|---|---|---|---|---|---|---|"]
    for e in experiments:
        claims = e["claims"]
        confirmed = sum(1 for c in claims if c["confirmed"] is True)
        link = report_link(e["name"])
        report = f"[{e['name']}/results.md]({link})" if link else "—"
        status = e["status"] + (f": {_cell(_shorten(e['message']))}"
                                if e.get("message") else "")
        if e.get("quick") and mode == "full":
            status += " (quick runs)"
        lines.append(f"| {e['name']} | {status} | {_seconds(e.get('wall_time_s'))}"
                     f" | {_seconds(e.get('cpu_time_s'))}"
                     f" | {_seconds(e.get('plot_time_s'))} | "
                     f"{confirmed}/{len(claims)} | {report} |")
    return lines


def _seeds_cell(seeds, verdict_mode):
    """The `over seeds` cell: the statistics' text, naming their runs' mode
    when it is not the verdict's beside it (seeds["mode"], set by a run with
    --seeds or by merge_seed_statistics)."""
    if not seeds:
        return "—"
    mode = seeds.get("mode")
    suffix = (f" ({mode}-mode runs)" if mode and verdict_mode
              and mode != verdict_mode else "")
    return _cell(seeds["text"] + suffix)


def claims_table(experiments, seed_only_claims=(), mode=None):
    """The claims table: every claim of every experiment (with its seed
    statistics, claim["seeds"], if any, the cell naming their mode where it
    is not `mode`, the verdicts'), then the seed claims of experiments not
    in the summary."""
    lines = [("| experiment | claim | thesis | simulation | confirmed? | "
              "verdict | over seeds |"), "|---|---|---|---|---|---|---|"]
    for e in experiments:
        for c in e["claims"]:
            seeds = c.get("seeds")
            lines.append(f"| {e['name']} | {_cell(c['claim'])} | "
                         f"{_cell(c['thesis'])} | {_cell(c['simulation'])} | "
                         f"{_confirmed_text(c['confirmed'])} | "
                         f"{_cell(_verdict_text(c))} | "
                         f"{_seeds_cell(seeds, mode)} |")
    for seeds in seed_only_claims:
        lines.append(f"| {seeds.get('experiment')} | {_cell(seeds['claim'])} | "
                     f"— | — | — | — | {_cell(seeds['text'])} |")
    if len(lines) == 2:
        lines.append("| — | no claims found in any results.json | | | | | |")
    return lines


README_BEGIN = "<!-- results: generated by drake-osc reproduce --readme; do not edit -->"
README_END = "<!-- results: end -->"


def readme_results(summary, out_dir, *, links_to=None):
    """The generated part of the results document (docs/RESULTS.md): the
    provenance line, the per-experiment table and the claims table of a
    reproduce.json summary. out_dir is named as the command gave it; the
    links to its reports and figures go through `links_to` (default out_dir),
    the same directory as seen from the document (links_of)."""
    links_to = out_dir if links_to is None else links_to
    h = summary["header"]
    commit = h.get("git_commit")
    lines = [f"Generated from `{out_dir}/{SUMMARY}`: `{h.get('command')}`, "
             f"{h.get('mode')} mode, started {h.get('date_utc')}, "
             f"{_seconds(h.get('wall_time_s'))} on {h.get('cpus')} CPUs "
             f"(load average at the end: {h.get('load_average') or '—'}), "
             f"commit {commit[:7] if commit else 'unknown'}"
             + (" with uncommitted changes" if h.get("git_dirty") else "")
             + f", drake {h.get('drake')}.", "", "### Per experiment", ""]
    for merged in summary.get("merged") or ():
        lines += [f"{merged['experiment']}: merged from "
                  f"`{merged['command']}`, {merged['mode']} mode, started "
                  f"{merged['date_utc']}, commit "
                  f"{(merged.get('git_commit') or 'unknown')[:7]}"
                  + (" with uncommitted changes" if merged.get("git_dirty")
                     else "") + f" ({merged['why']}).", ""]
    seeds = summary.get("merged_seeds")
    if seeds:
        lines += [f"Over seeds: the statistics of {seeds['claims']} comparison "
                  f"claims over {seeds['seeds']} robots are merged from "
                  f"`{seeds['command']}`, {seeds['mode']} mode, started "
                  f"{seeds['date_utc']}, commit "
                  f"{(seeds.get('git_commit') or 'unknown')[:7]}"
                  + (" with uncommitted changes" if seeds.get("git_dirty")
                     else "") + f" ({seeds['why']}).", ""]
    lines += summary_table(summary["experiments"],
                           lambda name: f"{links_to}/{name}/{REPORT}",
                           h.get("mode"))
    lines += ["", "### Claims", ""]
    lines += claims_table(summary["experiments"],
                          summary.get("seed_only_claims") or (), h.get("mode"))
    lines += ["", "### In short", ""] + claims_by_verdict(summary["experiments"])
    for e in summary["experiments"]:
        section = e.get("readme")
        if not isinstance(section, dict):
            continue
        lines += ["", f"### {section.get('title') or e['name']}", ""]
        lines += list(section.get("lines") or [])
        for figure in section.get("figures") or ():
            lines += ["", f"![{figure['title']}]({links_to}/{e['name']}/"
                          f"{figure['path']})"]
    return lines


def claims_by_verdict(experiments):
    """One bullet per verdict (the three levels first, then the two-level
    ones), listing its claims by experiment: the results' summary in words,
    generated from the claims table so that it cannot disagree with it."""
    from drake_osc.thesis.verdicts import CONFIRMED, DIRECTION, NOT_CONFIRMED

    order = [CONFIRMED, "confirmed", DIRECTION, NOT_CONFIRMED, "not confirmed"]
    groups = {}
    for e in experiments:
        for c in e["claims"]:
            groups.setdefault(_verdict_text(c), []).append((e["name"], c["claim"]))
    lines = []
    for verdict in sorted(groups, key=lambda v: (order.index(v) if v in order
                                                 else len(order), v)):
        claims = groups[verdict]
        lines.append(f"- **{verdict}** ({len(claims)}): " + "; ".join(
            f"{_cell(claim)} ({name})" for name, claim in claims) + ".")
    return lines or ["- no claims"]


def merge_into_summary(summary, other, *, why):
    """`summary` (a reproduce.json) with the experiments of `other` (another
    reproduce.json, e.g. a --quick --only run) in place of, or after, its
    own, each recorded in summary["merged"] with other's provenance and
    `why`: how the results' sample combines a full run with a newer experiment
    (tests/data/merge_reproduce_sample.py). A claim of the replaced
    experiment that carried seed statistics merged earlier
    (merge_seed_statistics) keeps them when `other` has none for it: they
    come from their own --seeds run, which summary["merged_seeds"] names."""
    merged = dict(summary, experiments=list(summary["experiments"]),
                  merged=[m for m in summary.get("merged") or ()])
    h = other["header"]
    for entry in other["experiments"]:
        names = [e["name"] for e in merged["experiments"]]
        entry = {k: v for k, v in entry.items() if k != "returned_files"}
        if entry["name"] in names:
            previous = merged["experiments"][names.index(entry["name"])]
            seeds = {c.get("id"): c["seeds"] for c in previous.get("claims", [])
                     if c.get("seeds")}
            entry["claims"] = [dict(c, seeds=c.get("seeds") or seeds.get(
                c.get("id"))) for c in entry.get("claims", [])]
            merged["experiments"][names.index(entry["name"])] = entry
        else:
            merged["experiments"].append(entry)
        merged["merged"] = [m for m in merged["merged"]
                            if m["experiment"] != entry["name"]] + [{
            "experiment": entry["name"], "command": h.get("command"),
            "mode": h.get("mode"), "date_utc": h.get("date_utc"),
            "git_commit": h.get("git_commit"), "git_dirty": h.get("git_dirty"),
            "why": why}]
    return merged


def merge_seed_statistics(summary, other, *, why):
    """`summary` with the seed statistics of `other` (a reproduce.json of a
    `--seeds N` run) on its claims of the same experiment and id, recorded in
    summary["merged_seeds"] with other's provenance and `why`; the claims
    themselves (one robot's verdicts) stay summary's. ValueError when other
    has no seed statistics."""
    h = other["header"]
    if (h.get("seeds") or 1) <= 1:
        raise ValueError("the run to merge has no seed statistics "
                         f"(its --seeds is {h.get('seeds') or 1})")
    statistics = {(e["name"], c.get("id")): c["seeds"]
                  for e in other["experiments"] for c in e["claims"]
                  if c.get("seeds")}
    statistics = {key: dict(value, mode=h.get("mode"))
                  for key, value in statistics.items()}
    merged = dict(summary, experiments=[
        dict(e, claims=[dict(c, seeds=statistics.get((e["name"], c.get("id")),
                                                     c.get("seeds")))
                        for c in e["claims"]])
        for e in summary["experiments"]])
    merged["merged_seeds"] = {
        "seeds": h.get("seeds"), "command": h.get("command"),
        "mode": h.get("mode"), "date_utc": h.get("date_utc"),
        "git_commit": h.get("git_commit"), "git_dirty": h.get("git_dirty"),
        "claims": sum(1 for e in summary["experiments"] for c in e["claims"]
                      if (e["name"], c.get("id")) in statistics),
        "why": why}
    return merged


def check_readme(readme_path):
    """The text of readme_path; ValueError if it lacks the results markers."""
    text = _read(readme_path)
    if text is None:
        raise ValueError("cannot read it")
    marked_block(text, README_BEGIN, README_END, what="results")
    return text


def links_of(out_dir, readme_path):
    """out_dir as a markdown link from readme_path's directory (both relative
    to the working directory, or absolute): "out/reproduce" from README.md,
    "../out/reproduce" from docs/RESULTS.md; an absolute out_dir stays so."""
    if os.path.isabs(out_dir):
        return out_dir
    here = os.path.dirname(os.path.abspath(readme_path))
    return os.path.relpath(os.path.abspath(out_dir), here).replace(os.sep, "/")


def write_readme_results(readme_path, summary, out_dir, *, links_to=None):
    """Replaces what lies between README_BEGIN and README_END in readme_path
    (docs/RESULTS.md) with readme_results(summary, out_dir), its links from
    readme_path's directory (links_to, default links_of(out_dir,
    readme_path)); ValueError without the markers."""
    check_readme(readme_path)
    if links_to is None:
        links_to = links_of(out_dir, readme_path)
    return replace_marked_block(readme_path, README_BEGIN, README_END,
                                readme_results(summary, out_dir,
                                               links_to=links_to))


def rewrite_report(out_dir, *, command=None):
    """Rebuilds out_dir/results.md from what is on disk (reproduce.json's
    outcomes if present, else every out_dir/<name>/results.json)."""
    previous = _read_json(os.path.join(out_dir, SUMMARY))
    if previous:
        outcomes = [{k: v for k, v in e.items() if k not in ("claims", "quick")}
                    for e in previous.get("experiments", [])]
        header = previous.get("header") or run_header(quick=False,
                                                      command=command)
        import_errors = previous.get("import_errors")
    else:
        outcomes = [{"name": n} for n in sorted(os.listdir(out_dir))
                    if os.path.isfile(os.path.join(out_dir, n, "results.json"))]
        quick = any((_read_json(os.path.join(out_dir, o["name"], "results.json"))
                     or {}).get("quick") for o in outcomes)
        header = run_header(quick=quick, command=command)
        import_errors = None
    return write_report(out_dir, outcomes, header=header,
                        import_errors=import_errors)
