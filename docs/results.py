#!/usr/bin/env python3
"""Results of the `pursuit` evaluation commands, kept reproducible.

Two subcommands (Python 3.11, standard library only):

  results.py record NAME -- COMMAND...   run COMMAND (which must write docs/results/NAME.json
                                         through its --json flag) and store next to the JSON
                                         docs/results/NAME.meta.json = {"command", "date", "git"}
  results.py render                      write docs/results.md from every stored NAME.json and
                                         NAME.meta.json, then docs/results/earlier.md verbatim

`make results-run` records the runs, `make results` renders; rendering only reads the stored
files, so it gives the same docs/results.md every time.
"""

from __future__ import annotations

import datetime
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
STORE = DOCS / "results"
OUT = DOCS / "results.md"
EARLIER = STORE / "earlier.md"


def git_describe() -> str:
    """The commit the run was made from, `-dirty` when the tree had changes."""
    rev = subprocess.run(["git", "rev-parse", "--short=12", "HEAD"], capture_output=True,
                         text=True, cwd=DOCS.parent, check=False).stdout.strip() or "unknown"
    # The stored results themselves do not make the code dirty.
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--", ".",
                            ":!docs/results", ":!docs/results.md"],
                           capture_output=True, text=True, cwd=DOCS.parent,
                           check=False).stdout.strip()
    return rev + ("-dirty" if dirty else "")


def record(name: str, command: list[str]) -> int:
    """Runs `command`, checks it wrote NAME.json, stores its meta file."""
    target = STORE / f"{name}.json"
    if str(target.relative_to(DOCS.parent)) not in command and str(target) not in command:
        print(f"results.py: the command must write {target.relative_to(DOCS.parent)} "
              "(pass it to --json)", file=sys.stderr)
        return 2
    STORE.mkdir(parents=True, exist_ok=True)
    git = git_describe()
    date = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    status = subprocess.run(command, cwd=DOCS.parent, check=False).returncode
    if status != 0:
        print(f"results.py: {name}: the command failed ({status}); nothing recorded",
              file=sys.stderr)
        return status
    json.loads(target.read_text())  # it must be the JSON the command promised
    shown = shlex.join(command)
    shared = os.environ.get("PURSUIT_SHARED")
    if shared:  # the data folder differs per machine: show the variable, not this path
        shown = shown.replace(shared.rstrip("/"), "$PURSUIT_SHARED")
    meta = {"command": shown, "date": date, "git": git}
    (STORE / f"{name}.meta.json").write_text(json.dumps(meta, indent=2) + "\n")
    print(f"recorded {target.relative_to(DOCS.parent)}")
    return 0


def f3(v) -> str:
    """A number as the tables show it (3 decimals), or a dash."""
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:.3f}"
    return str(v)


def table(header: list[str], rows: list[list]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(f3(c) for c in r) + " |" for r in rows]
    return lines


def kind_of(data: dict, command: str) -> str:
    """Which command produced `data` (by its command line, then by its shape)."""
    for k in ("eval colour", "eval detect", "eval track", "eval acquire", "bench pipeline",
              "mission"):
        if f"pursuit {k}" in command or f" {k} " in f" {command} ":
            return k
    if "stages" in data:
        return "bench pipeline"
    if "in_frame_ratio" in data:
        return "mission"
    return "unknown"


def colour(data: dict) -> list[str]:
    s = {r["method"]: r for r in data["summary"]}
    out = table(["method", "images", "F1 mean"],
                [[r["method"], r["images"], r["f1_mean"]] for r in data["summary"]])
    fixed = [m for m in ("hsv", "hsl", "hcv", "hcl") if m in s]
    if "amt" in s and fixed:
        best = max(fixed, key=lambda m: s[m]["f1_mean"])
        met = s["amt"]["f1_mean"] >= s[best]["f1_mean"]
        out += ["", f"- target `amt` ≥ every fixed space: {'met' if met else 'missed'} "
                f"(`amt` {s['amt']['f1_mean']:.3f}, best fixed `{best}` "
                f"{s[best]['f1_mean']:.3f})."]
    hpb = [m for m in s if m.startswith("hpb-")]
    if hpb and fixed:
        bh = max(hpb, key=lambda m: s[m]["f1_mean"])
        bc = max(fixed, key=lambda m: s[m]["f1_mean"])
        met = s[bh]["f1_mean"] >= s[bc]["f1_mean"]
        out += [f"- target best HPB ≥ best classic space: {'met' if met else 'missed'} "
                f"(`{bh}` {s[bh]['f1_mean']:.3f}, `{bc}` {s[bc]['f1_mean']:.3f})."]
    return out


def per_sequence(results: list) -> list[list]:
    """One row per tracker and sequence: the means over its starts (fps over all frames)."""
    groups: dict = {}
    for r in results:
        groups.setdefault((r["tracker"], r["sequence"]), []).append(r)
    rows = []
    for (tracker, seq), rs in groups.items():
        mean = lambda k: sum(r[k] for r in rs) / len(rs)
        aucs = [r["auc"] for r in rs]
        shown = f"{mean('auc'):.3f}"
        if len(rs) > 1:
            shown += f" ({min(aucs):.3f}–{max(aucs):.3f})"
        frames = sum(r["frames"] for r in rs)
        seconds = sum(r["frames"] / r["fps"] for r in rs if r["fps"] > 0)
        rows.append([tracker, seq, rs[0]["frames"], mean("mean_iou"), shown,
                     f"{frames / seconds:.1f}" if seconds else "—"])
    return rows


def track(data: dict) -> list[str]:
    starts = data.get("starts", 1)
    out = [f"Frames at {data.get('width')} px wide."]
    if data.get("zoom"):
        z = data["zoom"]
        out[0] += (f" Zoomed (`--zoom {z}`): the scene {'shrinks' if z < 1 else 'grows'} about "
                   f"the frame's centre to {z}× its start size over each sequence, so every "
                   "target's size changes that much (server/lab/src/eval/playback.rs).")
    if starts > 1:
        out += [f"{starts} starts per tracker and sequence (the ground truth's box and "
                "copies shifted by a twentieth of its side, evaluation.md §2.1): AUC is the "
                "mean over starts ± the standard deviation over starts of one start's mean; "
                "per sequence the range over starts is in brackets."]
    out += [""]
    auc = lambda r: (f"{r['auc']:.3f} ± {r['auc_spread']:.3f}" if "auc_spread" in r
                     else r["auc"])
    sized = all("size_log_ratio" in r for r in data["summary"])
    size = ["size ln(box/truth)"] if sized else []
    out += table(["tracker", "sequences", "AUC", "success_50", "precision_20"] + size + ["fps"],
                 [[r["tracker"], r["sequences"], auc(r), r["success_50"], r["precision_20"]]
                  + ([f"{r['size_log_ratio']:+.3f}"] if sized else []) + [f"{r['fps']:.1f}"]
                  for r in data["summary"]])
    if sized:
        out += ["", "size ln(box/truth): the mean log ratio of the box's side √(w·h) to the "
                "truth's (evaluation.md §2.1); below 0 the box is smaller than the person."]
    seqs = sorted({r["sequence"] for r in data["results"]})
    if len(seqs) > 1:
        out += ["", "Per sequence:", ""]
        out += table(["tracker", "sequence", "frames", "mean IoU", "AUC", "fps"],
                     per_sequence(data["results"]))
    attrs = [a for a in data.get("attributes", []) if a["frames"]]
    if attrs:
        out += ["", "Per attribute (frames of that kind, from the ground truth):", ""]
        out += table(["tracker", "attribute", "frames", "AUC", "success_50", "precision_20"],
                     [[a["tracker"], a["attribute"], a["frames"], a["auc"], a["success_50"],
                       a["precision_20"]] for a in attrs])
    s = {r["tracker"]: r for r in data["summary"]}
    ttt = [t for t in s if t.startswith("ttt")]
    if ttt and "csrt" in s:
        best = max(ttt, key=lambda t: s[t]["auc"])
        met = s[best]["auc"] >= s["csrt"]["auc"]
        gap = s[best]["auc"] - s["csrt"]["auc"]
        noise = ""
        if "auc_spread" in s[best] and "auc_spread" in s["csrt"]:
            within = abs(gap) <= s[best]["auc_spread"] + s["csrt"]["auc_spread"]
            noise = (f"; the gap {gap:+.3f} is {'within' if within else 'beyond'} the two "
                     "spreads")
        out += ["", f"- target TTT AUC ≥ CSRT's: {'met' if met else 'missed'} on "
                f"{split_words(data, seqs)} (`{best}` "
                f"{s[best]['auc']:.3f}, `csrt` {s['csrt']['auc']:.3f}{noise}; the target asks "
                "for sequences the tracker was not tuned on)."]
        if "kcf" in s:
            met = s[best]["fps"] >= s["kcf"]["fps"]
            out += [f"- target that variant's fps ≥ KCF's: {'met' if met else 'missed'} "
                    f"({s[best]['fps']:.1f} against {s['kcf']['fps']:.1f})."]
    return out


def split_words(data: dict, seqs: list) -> str:
    split = data.get("split")
    if split == "val":
        seen = ", though one diagnosis printed its frames: docs/vision.md §3.5" if seqs else ""
        return f"the validation split (kept out of tuning{seen})"
    if split == "dev":
        return "the development split"
    if split is None and not seqs:
        return "these photos"
    return "this sequence" if len(seqs) == 1 else "these sequences"


def photo_words(data: dict) -> str:
    """The photo split, without claiming it was never tuned on (see the target line)."""
    return {"val": "the validation photos", "dev": "the development photos"}.get(
        data.get("split"), "these photos")


GHD_FRAME_MS = 25.0
"""evaluation.md §3: GHD takes at most 25 ms per 640×360 frame."""


def detect(data: dict) -> list[str]:
    keys = ["images", "found_rate", "person_hit_50", "upper_hit_50", "template_purity_mean",
            "ms_median"]
    if any(r.get("frame_ms_median") is not None for r in data["summary"]):
        keys += ["frame_ms_median", "frame_ms_p90"]
    out = table(["detector"] + keys,
                [[r["detector"]] + [r.get(k) for k in keys] for r in data["summary"]])
    ghd = [r for r in data["summary"] if r["detector"].startswith("ghd")
           and r.get("upper_hit_50") is not None]
    if "frame_ms_median" in keys:
        timed = [r for r in data["summary"] if r.get("frame_ms_median") is not None]
        out += ["", "- `frame_ms_median` and `frame_ms_p90`: one GHD call per 640×360 frame of "
                "`--frames`, as the station's GHD thread runs it (candidates only), one thread. "
                "A timing run of a few detectors: the hit-rate target is judged on the runs "
                "that compare every variant."]
        out += [f"- target GHD ≤ {GHD_FRAME_MS:.0f} ms per 640×360 frame: "
                f"{'met' if r['frame_ms_median'] <= GHD_FRAME_MS else 'missed'} by "
                f"`{r['detector']}` (median {r['frame_ms_median']:.0f} ms)" for r in timed]
    elif ghd:
        best = max(ghd, key=lambda r: (r["upper_hit_50"], r.get("template_purity_mean") or 0))
        purity = best.get("template_purity_mean") or 0
        met = best["upper_hit_50"] >= 0.9 and purity >= 0.9
        out += ["", f"- target best GHD upper_hit_50 ≥ 0.9 and purity ≥ 0.9: "
                f"{'met' if met else 'missed'} on {photo_words(data)} "
                f"(`{best['detector']}` {best['upper_hit_50']:.3f} / {purity:.3f}; the target "
                "asks for photos the detector was not tuned on, and the GHD variants were "
                "developed before the split existed, with every photo in view)."]
    return out


def acquire(data: dict) -> list[str]:
    s = data["summary"]
    keys = ["photos", "refused", "visible_views", "proposed_rate", "acquired_rate",
            "passed_when_proposed", "photos_acquired", "false_acquisitions"]
    out = [f"Scenario `{data.get('scenario')}`, {split_words(data, []).replace('these photos', 'every photo')}.", ""]
    out += table(keys, [[s.get(k) for k in keys]])
    missed = [r["photo"] for r in data["results"]
              if r.get("refused") is None and not any(v["acquired"] for v in r["views"] if v["visible"])]
    refused = [r["photo"] for r in data["results"] if r.get("refused") is not None]
    if missed:
        out += ["", f"- never acquired in a view: {', '.join(missed)}"]
    if refused:
        out += [f"- refused (no usable person in the photo): {', '.join(refused)}"]
    return out


def bench(data: dict) -> list[str]:
    out = [f"{data.get('frames')} frames at {data.get('width')} px; sustainable loop rate "
           f"{data.get('loop_fps', 0):.1f} fps.", ""]
    out += table(["stage", "p50 ms", "p95 ms", "p99 ms"],
                 [[r["stage"], r["p50_ms"], r["p95_ms"], r["p99_ms"]] for r in data["stages"]])
    return out


def mission(data: dict) -> list[str]:
    return table(["field", "value"], [[k, v] for k, v in data.items() if not isinstance(v, (dict, list))])


RENDER = {"eval colour": colour, "eval track": track, "eval detect": detect,
          "eval acquire": acquire,
          "bench pipeline": bench, "mission": mission}


def section(name: str) -> list[str]:
    data = json.loads((STORE / f"{name}.json").read_text())
    meta_path = STORE / f"{name}.meta.json"
    if not meta_path.exists():
        raise SystemExit(f"results.py: {meta_path} missing: record {name} with "
                         "`results.py record` (make results-run)")
    meta = json.loads(meta_path.read_text())
    kind = kind_of(data, meta["command"])
    if kind not in RENDER:
        raise SystemExit(f"results.py: {name}.json: unknown kind of result")
    out = [f"## {name}", "", f"- command: `{meta['command']}`",
           f"- date: {meta['date']}", f"- commit: `{meta['git']}`",
           f"- data: `docs/results/{name}.json`", ""]
    return out + RENDER[kind](data) + [""]


SWEEP = "sweep-"
"""Runs named sweep-SCENARIO-PHOTO (`pursuit mission --target-photo`) share one section."""

ACQUIRE_WITHIN_S = 10.0
"""evaluation.md §3: a mission acquires within 10 s of the target being in view."""


def sweep(names: list[str]) -> list[str]:
    """The mission sweep: every scenario with target photos it does not name, one table."""
    runs, metas = [], []
    for n in names:
        scenario, photo = n[len(SWEEP):].rsplit("-", 1)
        runs.append((scenario, photo, json.loads((STORE / f"{n}.json").read_text())))
        meta_path = STORE / f"{n}.meta.json"
        if not meta_path.exists():
            raise SystemExit(f"results.py: {meta_path} missing: record {n} with "
                             "`results.py record` (make results-sweep)")
        metas.append(json.loads(meta_path.read_text()))
    in_time = [r for r in runs if r[2].get("acquired")
               and (r[2].get("time_to_acquire_s") or 0.0) <= ACQUIRE_WITHIN_S]
    false = sum(r[2].get("false_acquisitions") or 0 for r in runs)
    dates = sorted(m["date"] for m in metas)
    commits = sorted({m["git"] for m in metas})
    out = ["## mission-sweep", "",
           f"- command, one run per scenario and photo: `{metas[0]['command']}` with the "
           "scenario and `--target-photo` of each row",
           f"- dates: {dates[0]} to {dates[-1]}", f"- commit: `{', '.join(commits)}`",
           f"- data: `docs/results/{SWEEP}*.json`", "",
           f"Acquired within {ACQUIRE_WITHIN_S:.0f} s of the target's first visible frame: "
           f"**{len(in_time)}/{len(runs)}** runs; false acquisitions: **{false}**.", ""]
    rows = [[sc, ph, d.get("acquired"), d.get("time_to_acquire_s"), d.get("false_acquisitions"),
             d.get("in_frame_ratio"), d.get("lost_events"), d.get("reacquired")]
            for sc, ph, d in runs]
    out += table(["scenario", "target photo", "acquired", "time to acquire s",
                  "false acquisitions", "in_frame_ratio", "lost events", "reacquired"], rows)
    return out + [""]


def render() -> int:
    every = sorted(p.name[: -len(".json")] for p in STORE.glob("*.json")
                   if not p.name.endswith(".meta.json"))
    names = [n for n in every if not n.startswith(SWEEP)]
    swept = [n for n in every if n.startswith(SWEEP)]
    lines = ["# Results", "",
             "Generated by `make results` (`python3 docs/results.py render`) from the JSON that the "
             "commands below wrote into `docs/results/`; do not edit by hand. `make results-run` "
             "runs the commands again (release build, shared data in `$PURSUIT_SHARED`). Times "
             "are from a shared 2-core machine: compare them within one run only. The targets are "
             "those of [evaluation.md](evaluation.md) §3.", ""]
    for n in names:
        lines += section(n)
    if swept:
        lines += sweep(swept)
    if EARLIER.exists():
        lines += [EARLIER.read_text().rstrip(), ""]
    OUT.write_text("\n".join(lines))
    print(f"wrote {OUT.relative_to(DOCS.parent)} ({len(names)} result sets, {len(swept)} sweep runs)")
    return 0


def main(argv: list[str]) -> int:
    if argv[:1] == ["render"] and len(argv) == 1:
        return render()
    if len(argv) >= 4 and argv[0] == "record" and argv[2] == "--":
        return record(argv[1], argv[3:])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
