#!/usr/bin/python3
"""Benchmark protocol version 3's search and selection (docs/protocol.md, "Tuning, version 3").

    protocol_v3.py search [--budget B] [--entries E ...] [--scheduler ADDRESS | --workers N]
    protocol_v3.py status            the convergence rule, entry by entry and run by run
    protocol_v3.py select            the presets, fronts and bounds from the archives: search.json, search.md
    protocol_v3.py verify [--entry E --run R --generations G]   a run's first generations flown again
    protocol_v3.py plot              the fronts and presets of search.json, every run's best J: fronts.png, convergence.png
    protocol_v3.py mechanism         each balanced preset corner by corner, one knob step from it: mechanism.json, .md

Every entry's runs (five weights with search seed 1, w = 0.1 also with seed 2) are CMA-ES with
IPOP restarts from Debian's python3-cmaes, in the normalised log box of the entry's searched knobs.
The objective is the C++ one (helicontrol.fly_runs and helicontrol.protocol_objective); a
generation's points fan out over a Dask client as tasks of one gain set's 64 training runs.

The archive is the state. For every evaluation the search appends one line to
docs/results/v3/search/<entry>.jsonl.gz: the run, the restart, the generation, a hash of the point
and the objective's parts. A run is resumed by replaying its archive through the library: the same
seeds ask the same points (their hashes are checked), the archived parts answer them, and the run
continues where it stopped. So raising the budget continues every run, and `select` regenerates
every point of the archive without flying.
"""

import argparse
import gzip
import hashlib
import json
import math
import os
import sys
import time

import numpy as np
from cmaes import CMA

import helicontrol as hc
from helicontrol import _core

PROTOCOL = os.path.join("examples", "protocol", "v3")
OUT = os.path.join("docs", "results", "v3")
WEIGHTS = [0.0, 0.03, 0.1, 0.3, 1.0]
RUNS = [(w, 1) for w in WEIGHTS] + [(0.1, 2)]
FIRST_BUDGET = 1200
SIGMA0 = 0.3
LATENCY = {"latency_ticks": 1, "latency_servo_tau_s": [0.05] * 4}
REFUSED_J = 1000.0
REFUSED_PARTS = {"t": 0.0, "e": 0.0, "p": 0.0, "d": 0, "x": 1}  # a gain set refused at construction: nothing flown

# Knobs the protocol fixes, never searched (docs/protocol.md, "Tuning, version 3", search space):
# DI-ENMPC's servo model in its inversion must equal the servo lags the controller is told, and the
# protocol tells every controller the class's lags (LATENCY).
FIXED_BY_PROTOCOL = {"servo_inversion_tau"}

def searched_keys(table, values):
    """The knobs searched from a gain set: its knobs in name order, a refinement knob only when the
    set has it on, none the protocol fixes."""
    return [k for k in sorted(table) if (not table[k]["refinement"] or values[k] > 0) and k not in FIXED_BY_PROTOCOL]


# name: (controller, start preset, label); docs/protocol.md, "Entries of version 3".
ENTRIES = {
    "di-enmpc": ("di-enmpc", "paper-fixed", "DI-ENMPC as printed"),
    "enmpc": ("enmpc", "paper", "ENMPC+DOB"),
    "dob-csmc": ("dob-csmc", "paper", "DOB-CSMC"),
    "cascaded-pid": ("cascaded-pid", "first-principles", "cascaded PID (labelled)"),
    "di-enmpc-refined": ("di-enmpc", "refined", "DI-ENMPC with the project's refinements (labelled)"),
    "di-enmpc-servo": ("di-enmpc", "servo-tuned", "DI-ENMPC with the servo in its inversion (labelled)"),
}


# The archive names a known point by its preset's name when it was evaluated. Version 1's presets,
# evaluated before version 3's shipped, were "balanced" and "front-*"; once version 3's presets
# take those names, version 1's are "v1-balanced" and "v1-front-*" (docs/protocol.md, "Selection
# from the archive").
V1_NAMES = {"balanced", "front-0", "front-0.03", "front-0.3", "front-1"}


def known_preset_name(controller, archived):
    """The controller table's name today of a known point's preset."""
    if archived in V1_NAMES and "v1-" + archived in hc.presets(controller):
        return "v1-" + archived
    return archived


def run_name(w, seed):
    return "w%g-s%d" % (w, seed)


# ---- the search space -----------------------------------------------------------------------------

class Space:
    """An entry's searched knobs (the start's knobs; a refinement knob only when the start has it
    on; none the protocol fixes) and the map z in [0, 1]^n <-> knob values lo (hi / lo)^z."""

    def __init__(self, entry):
        self.entry = entry
        self.controller, self.preset, self.label = ENTRIES[entry]
        start = hc.controller(self.controller, self.preset, **LATENCY).knobs()
        table = hc.knobs(self.controller)
        self.keys = searched_keys(table, start)
        self.lo = np.array([table[k]["lo"] for k in self.keys], dtype=float)
        self.hi = np.array([table[k]["hi"] for k in self.keys], dtype=float)
        self.start = {k: start[k] for k in self.keys}
        self.z0 = np.clip(self.z_of(start), 0.0, 1.0)

    @property
    def dim(self):
        return len(self.keys)

    def z_of(self, values):
        v = np.array([values[k] for k in self.keys], dtype=float)
        return np.log(v / self.lo) / np.log(self.hi / self.lo)

    def knobs(self, z):
        v = self.lo * (self.hi / self.lo) ** np.asarray(z, dtype=float)
        return {k: float(min(max(x, lo), hi)) for k, x, lo, hi in zip(self.keys, v, self.lo, self.hi)}

    def spec(self, z=None, preset=None):
        """The gain set of point z (the start's other parameters, the protocol's latency), or of a
        shipped preset told the protocol's latency."""
        if preset is not None:
            return hc.controller(self.controller, preset, **LATENCY)
        return hc.controller(self.controller, self.preset, gains=self.knobs(z), **LATENCY)

    def known_presets(self):
        """The shipped presets of the controller whose searched knobs are the entry's."""
        table = hc.knobs(self.controller)
        out = []
        for p in hc.presets(self.controller):
            v = hc.controller(self.controller, p, **LATENCY).knobs()
            if searched_keys(table, v) == self.keys:
                out.append(p)
        return out


def point_hash(z):
    return hashlib.sha256(np.asarray(z, dtype=np.float64).tobytes()).hexdigest()[:16]


def J_of(parts, w):
    """J(p, w) from an evaluation's parts (docs/protocol.md, "Objective"): the C++ objective's
    arithmetic, tracking + w * effort + penalty, or 1000 for a refused gain set."""
    return REFUSED_J if parts["x"] else parts["t"] + w * parts["e"] + parts["p"]


# ---- one run: CMA-ES with IPOP restarts ----------------------------------------------------------

class Run:
    def __init__(self, space, w, seed):
        self.space, self.w, self.seed = space, w, seed
        self.name = run_name(w, seed)
        self.restart = -1
        self.evaluations = 0
        self.best_by_evaluation = []  # the run's best J after each evaluation
        self.points = []  # (z, parts) of every evaluation, in order (select)
        self._new_restart()

    def _new_restart(self):
        self.restart += 1
        n = self.space.dim
        self.lam = (4 + int(math.floor(3 * math.log(n)))) * 2 ** self.restart
        if self.restart == 0:
            mean = self.space.z0
        else:
            mean = np.random.default_rng([self.seed, self.restart]).uniform(0.0, 1.0, n)
        bounds = np.array([[0.0, 1.0]] * n)
        self.cma = CMA(mean=np.array(mean, dtype=float), sigma=SIGMA0, bounds=bounds, seed=1000 * self.seed + self.restart,
                       population_size=self.lam)
        self.generation = 0
        self.restart_best = []  # the restart's best J after each of its generations

    def ask(self):
        return [self.cma.ask() for _ in range(self.lam)]

    def tell(self, zs, parts):
        Js = [J_of(p, self.w) for p in parts]
        self.cma.tell(list(zip(zs, Js)))
        for z, p, J in zip(zs, parts, Js):
            self.evaluations += 1
            best = min(J, self.best_by_evaluation[-1]) if self.best_by_evaluation else J
            self.best_by_evaluation.append(best)
            self.points.append((np.array(z), p))
        self.generation += 1
        self.restart_best.append(min(Js + self.restart_best[-1:]))
        if self.cma.should_stop() or self._stagnant():
            self._new_restart()

    def _stagnant(self):
        """The restart's best J fell by no more than 0.1 % over its last 10 + ceil(30 n / lambda)
        generations."""
        g = 10 + int(math.ceil(30 * self.space.dim / self.lam))
        if len(self.restart_best) <= g:
            return False
        then, now = self.restart_best[-1 - g], self.restart_best[-1]
        return then - now <= 0.001 * abs(then)

    def best(self):
        return self.best_by_evaluation[-1] if self.best_by_evaluation else math.inf


# ---- the archive ----------------------------------------------------------------------------------

def archive_path(entry):
    return os.path.join(OUT, "search", entry + ".jsonl.gz")


def read_archive(entry):
    path = archive_path(entry)
    if not os.path.exists(path):
        return []
    with gzip.open(path, "rt") as f:
        return [json.loads(line) for line in f if line.strip()]


def append_archive(entry, lines):
    os.makedirs(os.path.dirname(archive_path(entry)), exist_ok=True)
    with gzip.open(archive_path(entry), "at") as f:
        for line in lines:
            f.write(json.dumps(line, sort_keys=True) + "\n")


def write_record(name, record, markdown):
    """<out>/<name>.json and the same record for a reader, <out>/<name>.md (a function of it)."""
    with open(os.path.join(OUT, name + ".json"), "w") as f:
        json.dump(record, f, indent=1, sort_keys=True)
        f.write("\n")
    with open(os.path.join(OUT, name + ".md"), "w") as f:
        f.write(markdown(record))
    print("wrote %s and %s.md" % (os.path.join(OUT, name + ".json"), name), flush=True)


def read_rounds():
    """The search's rounds (<out>/search/rounds.jsonl): evaluations, seconds, workers, budget."""
    path = os.path.join(OUT, "search", "rounds.jsonl")
    if not os.path.exists(path):
        return []
    with open(path) as f:
        return [json.loads(x) for x in f if x.strip()]


def parts_line(parts, scores):
    refused = any(not s.ok for s in scores)
    return {"t": parts["tracking"], "e": parts["effort"], "p": parts["penalty"], "d": parts["diverged"], "x": int(refused)}


def replay(space, archive):
    """The entry's runs and known points, rebuilt from its archive without flying: every run asks
    its points again, which must hash as archived, and is told the archived parts."""
    known = [a for a in archive if a["run"] == "known"]
    by_run = {}
    for a in archive:
        if a["run"] != "known":
            by_run.setdefault(a["run"], []).append(a)
    runs = []
    for w, seed in RUNS:
        r = Run(space, w, seed)
        lines = by_run.pop(r.name, [])
        i = 0
        while i < len(lines):
            zs = r.ask()
            gen = lines[i:i + len(zs)]
            if len(gen) < len(zs):
                raise SystemExit("%s %s: the archive ends inside a generation (%d of %d points)" %
                                 (space.entry, r.name, len(gen), len(zs)))
            for z, a in zip(zs, gen):
                if a["zh"] != point_hash(z) or a["r"] != r.restart or a["g"] != r.generation:
                    raise SystemExit("%s %s: evaluation %d is not the point the search asks again (restart %d, "
                                     "generation %d): the archive and the search disagree" %
                                     (space.entry, r.name, r.evaluations, r.restart, r.generation))
            r.tell(zs, gen)
            i += len(zs)
        runs.append(r)
    if by_run:
        raise SystemExit("%s: archive lines of unknown runs %s" % (space.entry, sorted(by_run)))
    return runs, known


# ---- evaluation on a Dask client -------------------------------------------------------------------

def _fly(runs, spec):
    return _core.fly_runs(runs, spec, 1)


class Evaluator:
    def __init__(self, client, runs):
        self.client = client
        self.runs = runs
        self.runs_future = client.scatter([runs], broadcast=True)[0]  # one object: the list of runs

    def parts(self, specs):
        """The objective's parts of every spec (None: refused at construction)."""
        futures = {i: self.client.submit(_fly, self.runs_future, s, pure=False) for i, s in enumerate(specs) if s is not None}
        out = []
        for i, s in enumerate(specs):
            if s is None:
                out.append(dict(REFUSED_PARTS))
                continue
            scores = futures[i].result()
            parts = hc.protocol_objective(self.runs, scores, 0.0)
            out.append(parts_line(parts, scores))
        return out


def flown_parts(runs, spec, threads):
    """A gain set flown on the training runs here (not on the cluster): its archive parts and the
    runs' scores."""
    scores = _core.fly_runs(runs, spec, threads)
    return parts_line(hc.protocol_objective(runs, scores, 0.0), scores), scores


def spec_or_refused(space, z=None, preset=None):
    try:
        return space.spec(z, preset)
    except ValueError:
        return None  # the controller refuses the gain set: J = 1000, nothing flown


def client_of(args):
    from dask.distributed import Client
    if args.scheduler:
        return Client(args.scheduler)
    from helicontrol import cluster
    return cluster.local_client(n_workers=args.workers)


def workers_of(client):
    return len(client.scheduler_info().get("workers", {}))


def search(args):
    entries = args.entries or list(ENTRIES)
    client = client_of(args)
    runs = hc.training_runs(PROTOCOL)
    ev = Evaluator(client, runs)
    state = {}
    for e in entries:
        space = Space(e)
        archive = read_archive(e)
        rs, known = replay(space, archive)
        if not known:  # the shipped presets first (docs/protocol.md, "Known points")
            names = space.known_presets()
            parts = ev.parts([spec_or_refused(space, preset=p) for p in names])
            append_archive(e, [dict(pt, run="known", preset=p) for p, pt in zip(names, parts)])
            print("%s: %d known presets evaluated (%s)" % (e, len(names), ", ".join(names)), flush=True)
        state[e] = (space, rs)
        print("%s: %d knobs (%s); resumed at %s evaluations" %
              (e, space.dim, ", ".join(space.keys), ", ".join("%s %d" % (r.name, r.evaluations) for r in rs)), flush=True)
    rounds_path = os.path.join(OUT, "search", "rounds.jsonl")
    stop = os.path.join(OUT, "search", "STOP")
    while True:
        if os.path.exists(stop):  # a clean stop between rounds: `touch <out>/search/STOP`
            os.remove(stop)
            print("stopped on request; the archive is whole", flush=True)
            break
        active = [(e, r) for e, (space, rs) in state.items() for r in rs if r.evaluations < args.budget]
        if not active:
            break
        t0 = time.time()
        asked, specs = [], []
        for e, r in active:
            zs = r.ask()
            asked.append((e, r, zs, r.restart, r.generation))
            specs.extend(spec_or_refused(state[e][0], z) for z in zs)
        parts = ev.parts(specs)
        k = 0
        for e, r, zs, restart, generation in asked:
            gen = parts[k:k + len(zs)]
            k += len(zs)
            r.tell(zs, gen)
            append_archive(e, [dict(p, run=r.name, r=restart, g=generation, zh=point_hash(z)) for z, p in zip(zs, gen)])
        seconds = time.time() - t0
        with open(rounds_path, "a") as f:
            f.write(json.dumps({"evaluations": len(specs), "seconds": round(seconds, 3), "workers": workers_of(client),
                                "budget": args.budget}) + "\n")
        done = sum(r.evaluations for _, (s, rs) in state.items() for r in rs)
        print("round: %d evaluations in %.1f s on %d workers (%.3f s each); %d evaluated in all, budget %d per run" %
              (len(specs), seconds, workers_of(client), seconds / max(1, len(specs)), done, args.budget), flush=True)
    client.close()


# ---- the convergence rule and the selection ---------------------------------------------------------

def convergence(rs, budget):
    """docs/protocol.md, "Convergence rule": (1) the two runs at w = 0.1 agree within 2 %; (2) every
    run lowered its best J by less than 0.5 % over the last quarter of the budget."""
    out = {"runs": {}, "met": True}
    for r in rs:
        n = min(budget, r.evaluations)
        if n < budget:
            out["runs"][r.name] = {"evaluations": r.evaluations, "met": False, "why": "budget not reached"}
            out["met"] = False
            continue
        b = r.best_by_evaluation
        q, end = b[(3 * budget) // 4 - 1], b[budget - 1]
        met = q - end <= 0.005 * end
        out["runs"][r.name] = {"evaluations": r.evaluations, "best_at_three_quarters": q, "best": end,
                               "last_quarter_change": (end - q) / q if q else 0.0, "met": met}
        out["met"] = out["met"] and met
    pair = [r for r in rs if r.w == 0.1]
    if len(pair) == 2 and all(r.evaluations >= budget for r in pair):
        J1, J2 = (r.best_by_evaluation[budget - 1] for r in pair)
        agree = abs(J1 - J2) <= 0.02 * min(J1, J2)
        out["seeds_at_0.1"] = {"J": [J1, J2], "relative_gap": abs(J1 - J2) / min(J1, J2), "met": agree}
        out["met"] = out["met"] and agree
    else:
        out["seeds_at_0.1"] = {"met": False, "why": "budget not reached"}
        out["met"] = False
    return out


def status(args):
    missing = 0
    for e in args.entries or list(ENTRIES):
        space = Space(e)
        rs, known = replay(space, read_archive(e))
        missing += sum(max(0, args.budget - r.evaluations) for r in rs)
        c = convergence(rs, args.budget)
        print("%s (%s): rule %s at budget %d" % (e, space.label, "met" if c["met"] else "not met", args.budget))
        for name, v in c["runs"].items():
            if "best" in v:
                print("  %s: %d evaluations, best J %.4f (%.4f at 3/4: %+.2f %%) %s" %
                      (name, v["evaluations"], v["best"], v["best_at_three_quarters"], 100 * v["last_quarter_change"],
                       "met" if v["met"] else "NOT met"))
            else:
                print("  %s: %d evaluations, %s" % (name, v["evaluations"], v["why"]))
        s = c["seeds_at_0.1"]
        if "J" in s:
            print("  w 0.1, seeds 1 and 2: J %.4f and %.4f, gap %.2f %% %s" %
                  (s["J"][0], s["J"][1], 100 * s["relative_gap"], "met" if s["met"] else "NOT met"))
        for name, p in sorted(entry_selection(e, args.budget)["presets"].items(), key=lambda x: x[1]["weight"]):
            print("  %s: J %.4f from %s; knobs on a bound: %s" % (name, p["J"], p["from"], ", ".join(p["on_bound"]) or "none"))
    rounds = read_rounds()
    print("compute (rounds.jsonl): %d rounds, %d evaluations, %.2f h; %d evaluations still missing at budget %d" %
          (len(rounds), sum(r["evaluations"] for r in rounds), sum(r["seconds"] for r in rounds) / 3600.0, missing,
           args.budget))
    for B in sorted({r["budget"] for r in rounds}):
        at = [r for r in rounds if r["budget"] == B]
        two = np.array([r["seconds"] / r["evaluations"] for r in at if r["workers"] == 2])
        line = "  rounds at budget %d: %d, %d evaluations, %.2f h" % (
            B, len(at), sum(r["evaluations"] for r in at), sum(r["seconds"] for r in at) / 3600.0)
        if len(two):
            line += "; s per evaluation over its %d rounds on 2 workers: median %.3f, 10 %% %.3f, 90 %% %.3f" % (
                len(two), np.median(two), np.percentile(two, 10), np.percentile(two, 90))
        print(line)


def preset_name(entry, w):
    base = "balanced" if w == 0.1 else "front-%g" % w
    return {"di-enmpc-refined": "refined-", "di-enmpc-servo": "servo-"}.get(entry, "") + base


def entry_selection(e, budget):
    """An entry's part of search.json: its presets (the archive's minimum at each weight), its
    front, its known points and its convergence record."""
    space = Space(e)
    rs, known = replay(space, read_archive(e))
    archive = [{"known": known_preset_name(space.controller, k["preset"]), "parts": k} for k in known]
    for r in rs:
        for i, (z, p) in enumerate(r.points):
            archive.append({"run": r.name, "index": i, "z": z, "parts": p})
    presets = {}
    for w in WEIGHTS:
        best = min(range(len(archive)), key=lambda i: (J_of(archive[i]["parts"], w), i))
        a = archive[best]
        p = a["parts"]
        knobs = (hc.controller(space.controller, a["known"], **LATENCY).knobs() if "known" in a else space.knobs(a["z"]))
        knobs = {k: knobs[k] for k in space.keys}
        z = space.z_of(knobs)
        presets[preset_name(e, w)] = {
            "weight": w, "J": J_of(p, w), "tracking": p["t"], "effort": p["e"], "penalty": p["p"], "diverged": p["d"],
            "from": ("known preset " + a["known"]) if "known" in a else "%s evaluation %d" % (a["run"], a["index"]),
            "knobs": knobs,
            "on_bound": [k for k, zk in zip(space.keys, z) if zk <= 0.01 or zk >= 0.99]}
    front = []
    clean = [a for a in archive if not a["parts"]["x"] and a["parts"]["d"] == 0 and a["parts"]["p"] == 0]
    for a in sorted(clean, key=lambda a: (a["parts"]["t"], a["parts"]["e"])):
        if not front or a["parts"]["e"] < front[-1]["effort"]:
            front.append({"tracking": a["parts"]["t"], "effort": a["parts"]["e"]})
    return {
        "controller": space.controller, "start": space.preset, "label": space.label, "knobs": space.keys,
        "evaluations": sum(r.evaluations for r in rs), "known": {known_preset_name(space.controller, k["preset"]): k for k in known},
        "convergence": convergence(rs, budget), "presets": presets, "front": front}


def select(args):
    record = {"protocol": 3, "budget": args.budget, "entries": {}}
    for e in args.entries or list(ENTRIES):
        record["entries"][e] = entry_selection(e, args.budget)
    rounds = read_rounds()
    record["compute"] = {"rounds": len(rounds), "evaluations": sum(r["evaluations"] for r in rounds),
                         "seconds": sum(r["seconds"] for r in rounds),
                         "workers": sorted({r["workers"] for r in rounds})}
    write_record("search", record, search_markdown)


def search_markdown(record):
    """search.json for a reader (docs/results/v3/search.md; docs/results.md splices its tables):
    the compute, the convergence rule entry by entry, and each entry's presets. A function of the
    record alone, so the test can write it again from the committed search.json."""
    B = record["budget"]
    entries = {n: record["entries"][n] for n in ENTRIES if n in record["entries"]}  # the page's order
    every = all(e["convergence"]["met"] for e in entries.values())
    c = record["compute"]
    out = ["# Protocol v3 search record at budget %d per run (`scripts/protocol_v3.py select --budget %d`)" % (B, B), ""]
    if not every:
        out += ["**The convergence rule is not met for every entry at this budget: no figure here is a result**",
                "(docs/protocol.md, \"Convergence rule\": the budget doubles for every entry).", ""]
    out += ["%d evaluations archived (known presets aside) in %d rounds, %.1f h of wall time on %s workers." %
            (sum(e["evaluations"] for e in entries.values()), c["rounds"], c["seconds"] / 3600.0,
             " or ".join(str(w) for w in c["workers"])), ""]
    out += ["| entry | rule at B = %d | largest last-quarter fall of best J (run) | w = 0.1, seeds 1 and 2 |" % B,
            "|---|---|---|---|"]
    for name, e in entries.items():
        conv = e["convergence"]
        reached = [(r, v) for r, v in conv["runs"].items() if "best" in v]
        if len(reached) < len(conv["runs"]):
            worst = "budget not reached by %d of %d runs" % (len(conv["runs"]) - len(reached), len(conv["runs"]))
        else:
            r, v = min(reached, key=lambda rv: rv[1]["last_quarter_change"])
            worst = "%+.2f %% (%s)" % (100 * v["last_quarter_change"], r)
        s = conv["seeds_at_0.1"]
        seeds = ("J %.4f and %.4f, gap %.2f %%" % (s["J"][0], s["J"][1], 100 * s["relative_gap"])) if "J" in s else s["why"]
        out.append("| %s | %s | %s | %s |" % (e["label"], "met" if conv["met"] else "not met", worst, seeds))
    out += ["", "Presets, each the archive's minimum of J(., w) at its weight (docs/protocol.md, \"Selection from the archive\"):", "",
            "| entry | preset | w | J | tracking | effort | penalty | diverged of 64 | from | knobs on a bound |",
            "|---|---|---|---|---|---|---|---|---|---|"]
    for name, e in entries.items():
        for pname, p in sorted(e["presets"].items(), key=lambda kv: kv[1]["weight"]):
            out.append("| %s | `%s` | %g | %.4f | %.4f | %.4f | %.4f | %d | %s | %s |" %
                       (e["label"], pname, p["weight"], p["J"], p["tracking"], p["effort"], p["penalty"], p["diverged"],
                        p["from"], ", ".join(p["on_bound"]) or "none"))
    return "\n".join(out) + "\n"


def verify(args):
    """Flies the first generations of one archived run again, and the entry's known presets, and
    compares every objective part with the archive bit for bit (ctest -L search,
    protocol_v3.replay): the record was made by this code, and the search asks what it asked."""
    space = Space(args.entry)
    archive = read_archive(args.entry)
    if not archive:
        raise SystemExit("%s: no archive at %s" % (args.entry, archive_path(args.entry)))
    by_name = {run_name(w, seed): (w, seed) for w, seed in RUNS}
    if args.run not in by_name:
        raise SystemExit("--run %s: not a run of the protocol (%s)" % (args.run, ", ".join(by_name)))
    runs = hc.training_runs(PROTOCOL)

    def fly(spec):
        if spec is None:
            return dict(REFUSED_PARTS)
        return flown_parts(runs, spec, args.threads)[0]

    keys = ("t", "e", "p", "d", "x")
    mismatches = []
    checked = 0
    for k in (a for a in archive if a["run"] == "known"):
        fresh = fly(spec_or_refused(space, preset=known_preset_name(space.controller, k["preset"])))
        checked += 1
        if any(fresh[key] != k[key] for key in keys):
            mismatches.append("known preset %s: archived %s, flown %s" % (k["preset"], [k[x] for x in keys], [fresh[x] for x in keys]))
    lines = [a for a in archive if a["run"] == args.run]
    r = Run(space, *by_name[args.run])
    i = 0
    for _ in range(args.generations):
        zs = r.ask()
        gen = lines[i:i + len(zs)]
        if len(gen) < len(zs):
            raise SystemExit("%s %s: the archive holds fewer than %d generations" % (args.entry, args.run, args.generations))
        parts = []
        for z, a in zip(zs, gen):
            if a["zh"] != point_hash(z) or a["r"] != r.restart or a["g"] != r.generation:
                mismatches.append("evaluation %d: the search asks another point than the archive's" % r.evaluations)
            fresh = fly(spec_or_refused(space, z))
            checked += 1
            if any(fresh[key] != a[key] for key in keys):
                mismatches.append("evaluation %d (restart %d, generation %d): archived %s, flown %s" %
                                  (i + len(parts), a["r"], a["g"], [a[x] for x in keys], [fresh[x] for x in keys]))
            parts.append(fresh)
        r.tell(zs, parts)
        i += len(zs)
    for m in mismatches:
        print("MISMATCH " + m)
    print("%s %s: %d evaluations flown again (the known presets and %d generations), %d mismatches" %
          (args.entry, args.run, checked, args.generations, len(mismatches)))
    sys.exit(1 if mismatches else 0)


def plot(args):
    """The fronts of search.json (docs/protocol.md, "The front"): per entry the non-dominated
    (tracking, effort) points of its archive without divergence or penalty, and its presets."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    with open(os.path.join(OUT, "search.json")) as f:
        record = json.load(f)
    fig, ax = plt.subplots(figsize=(10, 7))
    for i, (name, e) in enumerate(sorted(record["entries"].items())):
        color = "C%d" % i
        if e["front"]:
            ax.step([p["effort"] for p in e["front"]], [p["tracking"] for p in e["front"]], where="post", color=color,
                    label="%s (%s)" % (name, e["label"]))
        for preset, p in sorted(e["presets"].items()):
            if p["diverged"] == 0 and p["penalty"] == 0:
                ax.plot(p["effort"], p["tracking"], "o", color=color)
                ax.annotate("w %g" % p["weight"], (p["effort"], p["tracking"]), fontsize=7, xytext=(3, 3),
                            textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("effort (training objective, docs/protocol.md)")
    ax.set_ylabel("tracking (training objective)")
    met = all(e["convergence"]["met"] for e in record["entries"].values())
    ax.set_title("Protocol v3 fronts on the training set, budget %d per run%s" %
                 (record["budget"], "" if met else " (convergence rule NOT met: not a result)"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    path = os.path.join(OUT, "fronts.png")
    fig.savefig(path, dpi=110, bbox_inches="tight")
    print("wrote %s" % path)
    plt.close(fig)
    plot_convergence(record, plt)


def plot_convergence(record, plt):
    """convergence.png: per entry, every run's best J after each evaluation n (replayed from the
    archive, nothing flown) relative to its best at the budget, J_best(n) / J_best(B) - 1 (at the
    run's last evaluation while it is short of B), on a log scale. The convergence rule's second
    part (docs/protocol.md) holds for a run where its curve is below 0.5 % at 3B/4."""
    B = record["budget"]
    floor = 1e-5  # 0.001 %: a curve at 0 (no fall left) is drawn here
    names = [n for n in ENTRIES if n in record["entries"]]
    cols = 3
    rows = (len(names) + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(15, 4.8 * rows), squeeze=False, constrained_layout=True)
    for ax, name in zip(axes.flat, names):
        rs, _ = replay(Space(name), read_archive(name))
        for i, r in enumerate(rs):
            b = np.array(r.best_by_evaluation[:B])
            if not len(b) or b[-1] >= REFUSED_J:
                continue
            x = np.arange(1, len(b) + 1)
            ax.plot(x, np.maximum(b / b[-1] - 1.0, floor), color="C%d" % i, lw=1.2,
                    label="%s (%d, J %.4f)" % (r.name, len(b), b[-1]))
        ax.axvline(B, color="k", lw=0.8)
        ax.axvline(3 * B // 4, color="k", lw=0.8, ls=":")
        ax.axhline(0.005, color="r", lw=0.8, ls="--")
        ax.set_yscale("log")
        ax.set_ylim(floor * 0.8, 10.0)
        ax.set_xlim(0, B * 1.02)
        met = record["entries"][name]["convergence"]["met"]
        ax.set_title("%s\nrule %s at B = %d" % (record["entries"][name]["label"], "met" if met else "NOT met", B), fontsize=9)
        ax.set_xlabel("evaluations of the run")
        ax.set_ylabel("J_best(n) / J_best(B) - 1")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7, loc="upper right")
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle("Protocol v3 search: each run's best J against its best at the budget "
                 "(red: 0.5 %, dotted: 3B/4, solid: B; runs short of B against their last)")
    path = os.path.join(OUT, "convergence.png")
    fig.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(fig)
    print("wrote %s" % path)


# ---- what sets each balanced preset ------------------------------------------------------------------

STEP_Z = 0.1  # a knob step of the mechanism record: a tenth of the knob's range in z (a factor (hi/lo)^0.1)


def preset_spec(space, preset):
    """A selected preset of search.json as a ControllerSpec: a known point is its shipped preset told
    the protocol's latency, any other point the entry's start with the preset's knobs."""
    if preset["from"].startswith("known preset "):
        return space.spec(preset=preset["from"][len("known preset "):])
    return hc.controller(space.controller, space.preset, gains=preset["knobs"], **LATENCY)


def corner_of(run):
    p = run.scenario.to_dict()["plant"]
    return {"mass_scale": p["mass_scale"], "inertia_scale": p["inertia_scale"], "K_beta": p["K_beta"],
            "actuator_tau_s": p["actuator_tau_s"][0]}


def score_line(run, s):
    return {"flight": run.flight, "corner": run.corner, "ok": bool(s.ok), "diverged": bool(s.diverged),
            "completed": s.completed, "rmse": s.rmse, "effort": s.effort, "peak_tilt_rad": s.peak_tilt_rad,
            "time_on_limit_fraction": s.time_on_limit_fraction}


def limit_counts(scores):
    """What a penalty other than divergence comes from (docs/protocol.md, "Objective"): the runs that
    fly and spend more than 0.1 of the flight on a limit of the input box, or tilt beyond 0.7 rad."""
    fly = [s for s in scores if s.ok and not s.diverged]
    return {"on_limit_runs": sum(1 for s in fly if s.time_on_limit_fraction > 0.1),
            "on_limit_max": max((s.time_on_limit_fraction for s in fly), default=0.0),
            "tilt_runs": sum(1 for s in fly if s.peak_tilt_rad > 0.7),
            "tilt_max_rad": max((s.peak_tilt_rad for s in fly), default=0.0)}


def worst_corners(runs, scores):
    """Per flight, the corner whose tracking sets T_f (docs/protocol.md, "Objective": the worst
    corner over the runs that do not diverge), or None when all eight diverge."""
    out = {}
    for r, s in zip(runs, scores):
        if s.ok and not s.diverged and (r.flight not in out or s.rmse > out[r.flight][1]):
            out[r.flight] = (r.corner, s.rmse)
    return {f: out.get(f, (None, 0.0))[0] for f in sorted({r.flight for r in runs})}


def mechanism(args):
    """For every entry's `balanced` preset of search.json: its 64 training runs, corner by corner
    (flown again; the parts must equal the record's bit for bit), and the objective after a step of
    each searched knob by +-0.1 in z, with the runs that then diverge and the corners that set the
    worst-corner tracking. Writes mechanism.json and mechanism.md."""
    with open(os.path.join(OUT, "search.json")) as f:
        record = json.load(f)
    runs = hc.training_runs(PROTOCOL)
    corners = {}
    for r in runs:
        corners.setdefault(r.corner, corner_of(r))
    w = hc.balanced_weight
    out = {"protocol": 3, "budget": record["budget"], "step_z": STEP_Z, "weight": w,
           "converged": all(e["convergence"]["met"] for e in record["entries"].values()),
           "corners": {str(c): v for c, v in sorted(corners.items())},
           "flights": {str(r.flight): r.name for r in runs}, "entries": {}}
    for name in (n for n in ENTRIES if n in record["entries"]):
        space = Space(name)
        pname = preset_name(name, w)
        preset = record["entries"][name]["presets"][pname]
        parts, scores = flown_parts(runs, preset_spec(space, preset), args.threads)
        recorded = {"t": preset["tracking"], "e": preset["effort"], "p": preset["penalty"], "d": preset["diverged"]}
        if any(parts[k] != recorded[k] for k in recorded):
            raise SystemExit("%s %s: flown again, its parts %s differ from search.json's %s" % (name, pname, parts, recorded))
        z0 = space.z_of(preset["knobs"])
        steps = []
        for i, k in enumerate(space.keys):
            for sign in (-1, +1):
                z = z0.copy()
                z[i] = min(1.0, max(0.0, z0[i] + sign * STEP_Z))
                if z[i] == z0[i]:
                    continue  # on a bound: no step that way
                try:
                    spec = space.spec(z)
                except ValueError as err:  # refused at construction: the controller's message says why
                    steps.append({"knob": k, "z": float(z[i]), "value": space.knobs(z)[k], "refused": True,
                                  "why": str(err)})
                    continue
                pp, s = flown_parts(runs, spec, args.threads)
                steps.append({"knob": k, "z": float(z[i]), "value": space.knobs(z)[k], "refused": False,
                              "J": J_of(pp, w), "tracking": pp["t"], "effort": pp["e"], "penalty": pp["p"],
                              "diverged": pp["d"],
                              "diverged_runs": [[r.flight, r.corner] for r, x in zip(runs, s) if x.diverged],
                              **limit_counts(s),
                              "worst_corners": {str(f): c for f, c in worst_corners(runs, s).items()}})
        out["entries"][name] = {
            "label": space.label, "preset": pname, "J": J_of(parts, w), "tracking": parts["t"], "effort": parts["e"],
            "penalty": parts["p"], "diverged": parts["d"], "knobs": preset["knobs"],
            "z": {k: float(v) for k, v in zip(space.keys, z0)},
            "runs": [score_line(r, s) for r, s in zip(runs, scores)],
            "worst_corners": {str(f): c for f, c in worst_corners(runs, scores).items()}, "steps": steps}
        print("%s %s: J %.4f flown again as recorded; %d knob steps" % (name, pname, J_of(parts, w), len(steps)), flush=True)
    write_record("mechanism", out, mechanism_markdown)


def corners_text(worst):
    """The corners that set T_f, flight by flight ("-" where all eight diverge)."""
    return " ".join("−" if worst[f] is None else str(worst[f]) for f in sorted(worst, key=int))


def mechanism_markdown(m):
    """mechanism.json for a reader: a function of the record alone (the test writes it again)."""
    w = m["weight"]
    entries = {n: m["entries"][n] for n in ENTRIES if n in m["entries"]}
    out = ["# What sets each `balanced` preset of protocol v3 (`scripts/protocol_v3.py mechanism`)", ""]
    if not m["converged"]:
        out += ["**From a search record whose convergence rule is not met for every entry: no figure here is a result.**", ""]
    out += ["The presets of `search.json` (budget %d per run) flown again on the 64 training runs (their parts equal "
            "the record's bit for bit), and the objective J(., %g) after one step of each searched knob by %g of "
            "its range in z (docs/protocol.md, \"Search space\"), the other knobs held." % (m["budget"], w, m["step_z"]), "",
            "Corners of the training design (docs/protocol.md, \"Training set\"):", "",
            "| corner | mass | inertia | K_β (N m/rad) | actuator lag (s) |", "|---|---|---|---|---|"]
    for c, v in sorted(m["corners"].items(), key=lambda kv: int(kv[0])):
        out.append("| %s | × %g | × %g | %g | %g |" % (c, v["mass_scale"], v["inertia_scale"], v["K_beta"], v["actuator_tau_s"]))
    out += ["", "## The training runs, corner by corner", "",
            "Mean over the eight flights of each run's tracking (RMSe sum) and effort; `worst` counts the flights "
            "on which the corner sets the worst-corner tracking T_f; divergences of 8.", ""]
    ncorner = len(m["corners"])
    out += ["| entry | " + " | ".join("corner %d" % c for c in range(ncorner)) + " |",
            "|---|" + "---|" * ncorner]
    for name, e in entries.items():
        cells = []
        for c in range(ncorner):
            rs = [r for r in e["runs"] if r["corner"] == c]
            fly = [r for r in rs if r["ok"] and not r["diverged"]]
            worst = sum(1 for v in e["worst_corners"].values() if v == c)
            if fly:
                cells.append("%.3f, E %.2f, worst %d%s" % (sum(r["rmse"] for r in fly) / len(fly),
                                                            sum(r["effort"] for r in fly) / len(fly), worst,
                                                            ", %d div" % (len(rs) - len(fly)) if len(fly) < len(rs) else ""))
            else:
                cells.append("all diverge")
        out.append("| %s `%s` (J %.4f) | %s |" % (e["label"], e["preset"], e["J"], " | ".join(cells)))
    flights = sorted({r["flight"] for e in entries.values() for r in e["runs"]})
    names = {int(f): n for f, n in m["flights"].items()}
    out += ["", "Per flight, the worst-corner tracking T_f (the corner that sets it) and the worst-corner effort E_f:", "",
            "| entry | " + " | ".join("%d `%s`" % (f, names.get(f, "")) for f in flights) + " |", "|---|" + "---|" * len(flights)]
    for name, e in entries.items():
        cells = []
        for f in flights:
            fly = [r for r in e["runs"] if r["flight"] == f and r["ok"] and not r["diverged"]]
            if not fly:
                cells.append("all diverge")
                continue
            worst = max(fly, key=lambda r: r["rmse"])
            cells.append("%.3f (%d), E %.2f" % (worst["rmse"], worst["corner"], max(r["effort"] for r in fly)))
        out.append("| %s `%s` | %s |" % (e["label"], e["preset"], " | ".join(cells)))
    out += ["", "The presets against the soft limits of the objective (a penalty above 0.7 rad of peak tilt and above "
            "0.1 of the flight on a limit of the input box), over the runs that fly:", "",
            "| entry | largest peak tilt (rad), its run (flight, corner) | largest time on a limit, its run |", "|---|---|---|"]
    for name, e in entries.items():
        fly = [r for r in e["runs"] if r["ok"] and not r["diverged"]]
        if not fly:
            out.append("| %s | all diverge | |" % e["label"])
            continue
        t = max(fly, key=lambda r: r["peak_tilt_rad"])
        l = max(fly, key=lambda r: r["time_on_limit_fraction"])
        out.append("| %s `%s` | %.3f (%d, %d) | %.3f (%d, %d) |" % (e["label"], e["preset"], t["peak_tilt_rad"], t["flight"],
                                                                   t["corner"], l["time_on_limit_fraction"], l["flight"], l["corner"]))
    out += ["", "## One knob step from each preset", "",
            "ΔJ = J(step) − J(preset) at w = %g; a step that lowers J (ΔJ < 0) is a point the search has not seen "
            "that beats the preset. `diverged` lists the (flight, corner) runs that diverge after the step; "
            "`T_f set by` the corners that set the worst-corner tracking, flight 1 to 8 (− where all eight diverge)." % w, "",
            "| entry | steps | refused | lower J | largest fall of J | raise J by more than 1 % |", "|---|---|---|---|---|---|"]
    for name, e in entries.items():
        flown = [s for s in e["steps"] if not s["refused"]]
        lower = [s for s in flown if s["J"] < e["J"]]
        fall = min(lower, key=lambda s: s["J"]) if lower else None
        out.append("| %s `%s` | %d | %d | %d | %s | %d |" % (
            e["label"], e["preset"], len(e["steps"]), len(e["steps"]) - len(flown), len(lower),
            "%.2f %% (%s to %.4g)" % (100 * (e["J"] - fall["J"]) / e["J"], fall["knob"], fall["value"]) if fall else "none",
            sum(1 for s in flown if s["J"] > 1.01 * e["J"])))
    out += [""]
    for name, e in entries.items():
        out += ["### %s `%s`" % (e["label"], e["preset"]), "",
                "| knob | value (z) | step to (z) | ΔJ | Δtracking | Δeffort | penalty (runs on a limit > 0.1, tilted > 0.7 rad) | diverged | T_f set by |",
                "|---|---|---|---|---|---|---|---|---|"]
        for s in e["steps"]:
            k = s["knob"]
            head = "%s | %.4g (%.2f) | %.4g (%.2f)" % (k, e["knobs"][k], e["z"][k], s["value"], s["z"])
            if s["refused"]:
                out.append("| %s | refused: %s | | | | | |" % (head, " ".join(s["why"].split()).replace("|", "/")))
                continue
            div = ", ".join("(%d, %d)" % (f, c) for f, c in s["diverged_runs"]) or "none"
            tf = corners_text(s["worst_corners"])
            pen = "%.3f" % s["penalty"]
            if s["on_limit_runs"] or s["tilt_runs"]:
                pen += " (%d, max %.2f; %d, max %.2f)" % (s["on_limit_runs"], s["on_limit_max"], s["tilt_runs"], s["tilt_max_rad"])
            out.append("| %s | %+.4f | %+.4f | %+.4f | %s | %s | %s |" %
                       (head, s["J"] - e["J"], s["tracking"] - e["tracking"], s["effort"] - e["effort"], pen, div, tf))
        out += ["", "The preset's own T_f set by: %s." % corners_text(e["worst_corners"]), ""]
    return "\n".join(out) + "\n"


def main():
    global OUT
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="command", required=True)
    for name in ("search", "status", "select"):
        p = sub.add_parser(name)
        p.add_argument("--budget", type=int, default=FIRST_BUDGET, help="evaluations per run (default %d)" % FIRST_BUDGET)
        p.add_argument("--entries", nargs="*", choices=list(ENTRIES), help="default: every entry")
        p.add_argument("--out", default=OUT, help="the record's folder (default %s)" % OUT)
        if name == "search":
            p.add_argument("--scheduler", help="address of a Dask scheduler (default: a LocalCluster here)")
            p.add_argument("--workers", type=int, default=None, help="LocalCluster workers (default: the cores)")
    p = sub.add_parser("plot", help="the fronts and presets of search.json, every run's best J: fronts.png, convergence.png")
    p.add_argument("--out", default=OUT, help="the record's folder (default %s)" % OUT)
    p = sub.add_parser("mechanism", help="each balanced preset corner by corner, and one knob step from it: mechanism.json, .md")
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default=OUT, help="the record's folder (default %s)" % OUT)
    p = sub.add_parser("verify", help="fly an archived run's first generations again and compare bit for bit")
    p.add_argument("--entry", default="di-enmpc", choices=list(ENTRIES))
    p.add_argument("--run", default="w0.1-s1", help="the run (default w0.1-s1)")
    p.add_argument("--generations", type=int, default=2, help="generations flown again (default 2)")
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default=OUT, help="the record's folder (default %s)" % OUT)
    args = ap.parse_args()
    OUT = args.out
    {"search": search, "status": status, "select": select, "verify": verify, "plot": plot,
     "mechanism": mechanism}[args.command](args)


if __name__ == "__main__":
    main()
