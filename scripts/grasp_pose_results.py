"""docs/grasp_pose/RESULTS.md from the pipeline's outputs in docs/grasp_pose/ (nothing is re-run).

    python scripts/grasp_pose_results.py [--docs docs/grasp_pose]

Tables: direction and wrist accuracy beside Choi et al. 2018's, the noise and occlusion sweeps,
grasp success on the unseen objects (overall and per object), the networks' training, the Panda
reach comparison and the depth-backend benchmark; every rate with its 95 % Wilson interval.
"""

from __future__ import annotations

import argparse
import json
import pathlib

from softgrasp_gym.grasp_pose.commands import METHODS, comparison_table
from softgrasp_gym.io import atomic_write_text


def fmt(r: dict, digits: int = 1) -> str:
    return f"{100 * r['rate']:.{digits}f} [{100 * r['ci95'][0]:.{digits}f}, {100 * r['ci95'][1]:.{digits}f}]"


def sweep_table(robustness: dict, kind: str, measure: str) -> list[str]:
    levels = list(robustness[kind])
    head = "noise fraction" if kind == "noise" else "removed planes"
    lines = [f"| {head} | " + " | ".join(METHODS) + " |", "|---" * (len(METHODS) + 1) + "|"]
    for level in levels:
        row = robustness[kind][level]
        lines.append(f"| {level} | " + " | ".join(fmt(row[m][measure], 0) for m in METHODS) + " |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--docs", type=pathlib.Path, default=pathlib.Path("docs/grasp_pose"))
    docs = parser.parse_args().docs
    ev = json.loads((docs / "evaluation" / "evaluation.json").read_text())
    su = json.loads((docs / "success.json").read_text())
    commit = (docs / "COMMIT").read_text().strip()
    out = ["# GraspPose-v0 results (Choi et al. 2018)", "",
           f"Made at commit `{commit}` by `scripts/grasp_pose_pipeline.sh` (the command and the stage times: `COMMAND`); "
           "this file by `python scripts/grasp_pose_results.py`. Rates in %, 95 % Wilson intervals in brackets.", ""]  # fmt: skip
    t, tr = ev["test"], ev["train"]
    out += [f"Labels: train {tr['instances']} placements (root seed {tr['root_seed']}), test {t['instances']} placements "
            f"of the 10 unseen objects (root seed {t['root_seed']}), hand {t['hand']}, MuJoCo {t['mujoco_version']}; "
            f"{ev['test_grids']} test grids (each placement's own grid and its 5 grids turned for the side directions). "
            "Per-object label rates: `labels_train.txt`, `labels_test.txt`; label reproduction at the commit: "
            "`relabel_check.json`.", "", "## Direction and wrist accuracy on the test grids", "",
            comparison_table(ev["accuracy"]).rstrip(), "",
            f"SVM: {ev['svm']['model']}, trained on the {ev['svm']['train_samples']} training grids in "
            f"{ev['svm']['seconds']} s.", ""]  # fmt: skip
    prior_path = docs / "prior.json"
    prior = json.loads(prior_path.read_text()) if prior_path.exists() else None
    if prior:
        a, pp = prior["accuracy"], prior["prior_pose"]
        out += [f"PRIOR (`prior.json`, made at `{prior['commit']}` by `scripts/grasp_pose_prior.py` with the same "
                f"checkpoints): the training labels' most frequent direction and wrist angle, whatever the grid "
                f"({pp['direction']}, {pp['wrist_deg']:.0f} deg): direction {fmt(a['direction'])} "
                f"({a['direction']['k']}/{a['direction']['n']}), wrist {fmt(a['wrist'])} ({a['wrist']['k']}/{a['wrist']['n']}).",
                "", "What each method picks on the test grids (directions on the placements' own grids, wrist angles on "
                f"all {prior['test_grids']} grids):", "",
                "| method | " + " | ".join(prior["choices_on_test_grids"]["PRIOR"]["direction"]) + " | "
                + " | ".join(f"wrist {w}" for w in prior["choices_on_test_grids"]["PRIOR"]["wrist_deg"]) + " |",
                "|---" * 11 + "|"]  # fmt: skip
        for name, c in prior["choices_on_test_grids"].items():
            out.append(f"| {name} | " + " | ".join(str(v) for v in c["direction"].values()) + " | "
                       + " | ".join(str(v) for v in c["wrist_deg"].values()) + " |")  # fmt: skip
        out.append("")
    out += ["## Robustness (plot: `evaluation/robustness.png`)", ""]
    for kind, what in (("noise", "free voxels turned occupied"), ("occlusion", "outermost occupied planes removed from one side")):
        for measure in ("direction", "wrist"):
            out += [f"{measure.capitalize()} accuracy, {kind} ({what}):", "", *sweep_table(ev["robustness"], kind, measure), ""]
    out += ["## Grasp success on the unseen objects", "",
            f"{su['tries_per_object']} fresh placements per object (root seed {su['seed']}), one grasp each, the same "
            f"placements for every chooser; hand {su['hand']}; {su['seconds']} s.", "",
            "| chooser | success (ours) | paper |", "|---|---|---|"]  # fmt: skip
    for name, r in su["results"].items():
        paper = su["paper"].get(name)
        out.append(f"| {name} | {fmt(r['overall'])} ({r['overall']['k']}/{r['overall']['n']}) | "
                   f"{'-' if paper is None else f'{100 * paper:.0f}'} |")  # fmt: skip
    if prior:
        o = prior["success"]["overall"]
        out.append(f"| PRIOR (`prior.json`) | {fmt(o)} ({o['k']}/{o['n']}) | - |")
    names = list(su["results"])
    out += ["", "| object | " + " | ".join(names) + " |", "|---" * (len(names) + 1) + "|"]
    for obj in su["results"][names[0]]["per_object"]:
        out.append(f"| {obj} | " + " | ".join(f"{su['results'][n]['per_object'][obj]['k']}/{su['tries_per_object']}"
                                             for n in names) + " |")  # fmt: skip
    if prior:
        out[-len(su["results"][names[0]]["per_object"]) - 2] += " PRIOR |"
        out[-len(su["results"][names[0]]["per_object"]) - 1] += "---|"
        for i, obj in enumerate(su["results"][names[0]]["per_object"]):
            out[-len(su["results"][names[0]]["per_object"]) + i] += f" {prior['success']['per_object'][obj]['k']}/{su['tries_per_object']} |"
    out += ["", "## Training", "", "| network | samples | epochs | seconds | torch threads | loss per epoch |", "|---|---|---|---|---|---|"]
    for name in ("cnn", "fcn"):
        c = json.loads((docs / f"{name}_config.json").read_text())
        tr_ = c["training"]
        losses = ", ".join(f"{v:.4f}" for v in tr_["loss_history"])
        out.append(f"| {c['arch']} | {tr_['samples']} | {tr_['epochs']} | {tr_['seconds']} | {tr_['torch_threads']} | {losses} |")
    panda = docs / "panda.json"
    if panda.exists():
        p = json.loads(panda.read_text())
        reach_p = sum(v["panda_reached"] for v in p["per_pose"].values()) / len(p["per_pose"])
        reach_f = sum(v["floating_reached"] for v in p["per_pose"].values()) / len(p["per_pose"])
        out += ["", "## Panda mount against the floating wrist", "",
                f"{len(p['placements'])} training placements x 24 poses (`panda.json`, `panda.txt`): pre-grasp reached "
                f"{100 * reach_p:.1f} % on the arm, {100 * reach_f:.1f} % floating; success {100 * p['panda_success']:.1f} % "
                f"on the arm, {100 * p['floating_success']:.1f} % floating; the same outcome in {100 * p['agreement']:.1f} %."]  # fmt: skip
    depth = docs / "depth_benchmark.json"
    if depth.exists():
        d = json.loads(depth.read_text())
        out += ["", "## Depth backends (`depth_benchmark.json`)", "",
                f"{d['objects']} objects x {d['repeats']} repeats; 1-min load average {d['load_average_start'][0]:.2f} at the start, "
                f"{d['load_average_end'][0]:.2f} at the end (CPU times on the shared 2-core machine).", "",
                "| resolution | ray cast ms/view | GL ms/view | same hit/miss | depth diff median / p99 / p99.9 / max (mm) | voxel IoU mean / min |",
                "|---|---|---|---|---|---|"]  # fmt: skip
        for res, r in d["resolutions"].items():
            dd, iou = r["depth_difference_mm"], r["voxel_iou"]
            diffs = " / ".join(f"{dd[k]:.2g}" for k in ("median", "p99", "p99.9", "max"))
            out.append(f"| {res} | {r['ms_per_view']['raycast']} | {r['ms_per_view']['gl']} | {r['same_hit_or_miss']} | "
                       f"{diffs} | {iou['mean']} / {iou['min']} |")  # fmt: skip
    atomic_write_text(docs / "RESULTS.md", "\n".join(out) + "\n")
    print(f"wrote {docs / 'RESULTS.md'}")


if __name__ == "__main__":
    main()
