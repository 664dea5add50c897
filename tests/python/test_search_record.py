"""Protocol version 3's search record (docs/results/v3/search.json) against its archive
(docs/results/v3/search/*.jsonl.gz), without flying (docs/protocol.md, "Tuning, version 3").

The expected values are computed here from the page's definitions, not taken from the selection's
code: J(., w) = tracking + w * effort + penalty (1000 for a refused point) from each archived
point's parts; a run's best after each of its evaluations, in the archive's order; the front as the
points no clean point dominates. The search driver is used only to replay the archive (the points'
knob values are not stored: the seeded search asks them again and the archive's hashes check it).
"""

import gzip
import importlib.util
import json
import math
import os

import numpy as np
import pytest

import helicontrol as hc

RECORD = os.path.join("docs", "results", "v3", "search.json")
ARCHIVE = os.path.join("docs", "results", "v3", "search")
WEIGHTS = [0.0, 0.03, 0.1, 0.3, 1.0]


def page_J(parts, w):
    if parts["x"]:
        return 1000.0
    return parts["t"] + w * parts["e"] + parts["p"]


def archive_lines(entry):
    with gzip.open(os.path.join(ARCHIVE, entry + ".jsonl.gz"), "rt") as f:
        return [json.loads(line) for line in f if line.strip()]


@pytest.fixture(scope="module")
def record():
    with open(RECORD) as f:
        return json.load(f)


@pytest.fixture(scope="module")
def driver():
    pytest.importorskip("cmaes")
    spec = importlib.util.spec_from_file_location("protocol_v3", os.path.join("scripts", "protocol_v3.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_record_covers_every_entry_of_the_page(record, driver):
    assert record["protocol"] == 3
    assert sorted(record["entries"]) == sorted(driver.ENTRIES)
    for name, e in record["entries"].items():
        lines = archive_lines(name)
        assert e["evaluations"] == sum(1 for a in lines if a["run"] != "known"), name
        assert sorted(e["known"]) == sorted(driver.known_preset_name(e["controller"], a["preset"])
                                            for a in lines if a["run"] == "known"), name


@pytest.mark.parametrize("w", WEIGHTS)
def test_each_preset_is_its_archives_minimum_at_its_weight(record, driver, w):
    for name, e in record["entries"].items():
        lines = archive_lines(name)
        Js = [page_J(a, w) for a in lines]
        presets = [p for p in e["presets"].values() if p["weight"] == w]
        assert len(presets) == 1, (name, w)
        p = presets[0]
        assert p["J"] == min(Js), (name, w)
        # the point it names holds these parts
        if p["from"].startswith("known preset "):
            a = next(a for a in lines if a["run"] == "known" and
                     driver.known_preset_name(e["controller"], a["preset"]) == p["from"][len("known preset "):])
        else:
            run, _, index = p["from"].split(" ")
            a = [a for a in lines if a["run"] == run][int(index)]
        assert (a["t"], a["e"], a["p"], a["d"]) == (p["tracking"], p["effort"], p["penalty"], p["diverged"]), (name, w)
        assert page_J(a, w) == p["J"]
        # no known preset (a shipped gain set told the protocol's latency) is below it
        for k in (a for a in lines if a["run"] == "known"):
            assert page_J(k, w) >= p["J"], (name, w, k["preset"])


def test_the_presets_knobs_are_the_points_they_name(record, driver):
    for name, e in record["entries"].items():
        space = driver.Space(name)
        assert space.keys == e["knobs"], name
        runs, _ = driver.replay(space, archive_lines(name))
        by_name = {r.name: r for r in runs}
        table = hc.knobs(space.controller)
        for preset, p in e["presets"].items():
            if p["from"].startswith("known preset "):
                want = hc.controller(space.controller, p["from"][len("known preset "):], **driver.LATENCY).knobs()
            else:
                run, _, index = p["from"].split(" ")
                want = space.knobs(by_name[run].points[int(index)][0])
            assert p["knobs"] == {k: want[k] for k in space.keys}, (name, preset)
            # a knob within 1 % (in z) of a bound of its range, recomputed from the ranges
            near = []
            for k, v in p["knobs"].items():
                lo, hi = table[k]["lo"], table[k]["hi"]
                z = math.log(v / lo) / math.log(hi / lo)
                if z <= 0.01 or z >= 0.99:
                    near.append(k)
            assert sorted(p["on_bound"]) == sorted(near), (name, preset)


def test_the_convergence_record_is_the_archives(record):
    budget = record["budget"]
    for name, e in record["entries"].items():
        lines = [a for a in archive_lines(name) if a["run"] != "known"]
        c = e["convergence"]
        best = {}
        for a in lines:
            w = float(a["run"].split("-")[0][1:])
            J = page_J(a, w)
            b = best.setdefault(a["run"], [])
            b.append(min(J, b[-1]) if b else J)
        met = True
        for run, b in best.items():
            got = c["runs"][run]
            assert got["evaluations"] == len(b), (name, run)
            if len(b) < budget:
                assert not got["met"]
                met = False
                continue
            q, end = b[(3 * budget) // 4 - 1], b[budget - 1]
            assert got["best"] == end and got["best_at_three_quarters"] == q, (name, run)
            assert got["met"] == (q - end <= 0.005 * end), (name, run)
            met = met and got["met"]
        pair = [best.get("w0.1-s1", []), best.get("w0.1-s2", [])]
        if all(len(b) >= budget for b in pair):
            J1, J2 = pair[0][budget - 1], pair[1][budget - 1]
            assert c["seeds_at_0.1"]["J"] == [J1, J2]
            assert c["seeds_at_0.1"]["met"] == (abs(J1 - J2) <= 0.02 * min(J1, J2))
            met = met and c["seeds_at_0.1"]["met"]
        else:
            met = False
        assert c["met"] == met, name


def test_the_front_is_the_non_dominated_clean_points(record):
    for name, e in record["entries"].items():
        clean = np.array([(a["t"], a["e"]) for a in archive_lines(name) if not a["x"] and a["d"] == 0 and a["p"] == 0])
        front = np.array([(f["tracking"], f["effort"]) for f in e["front"]])
        if len(clean) == 0:
            assert len(front) == 0
            continue
        for t, ef in front:  # no clean point dominates a front point
            dominated = (clean[:, 0] <= t) & (clean[:, 1] <= ef) & ((clean[:, 0] < t) | (clean[:, 1] < ef))
            assert not dominated.any(), (name, t, ef)
        for t, ef in clean:  # every clean point is matched or dominated by a front point
            assert ((front[:, 0] <= t) & (front[:, 1] <= ef)).any(), (name, t, ef)


def test_the_readers_record_is_the_records(record, driver):
    """docs/results/v3/search.md is search.json written for a reader, by the same select: it must
    be what the committed search.json gives, so its tables (spliced into docs/results.md) never
    drift from the record."""
    with open(os.path.join("docs", "results", "v3", "search.md")) as f:
        assert f.read() == driver.search_markdown(record)
