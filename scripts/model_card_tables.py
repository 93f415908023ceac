"""Print the model card's result tables from the committed evaluations (docs/predictors/).

Run from the repository root after scripts/train_pretrained.sh; paste the output into
softgrasp_gym/predictor/weights/MODEL_CARD.md.
"""

from __future__ import annotations

import json
import os
import pathlib

import numpy as np

from softgrasp_gym.datasets.storage import load_dataset

EVAL = pathlib.Path("docs/predictors")
DATA = pathlib.Path(os.environ.get("DATA", "data"))


def _load(name: str) -> dict:
    return json.loads((EVAL / name / "evaluation.json").read_text())


def _pct(v) -> str:
    return "n/a" if v is None else f"{v:.1f}%"


def _s(v) -> str:
    return "n/a" if v is None else f"{v:.2f} s"


def main() -> None:
    c = _load("softhand-arapi16-classifier")
    p = _load("softhand-arapi16-predictor")
    f, s, o = p["failures"], p["successes"], p["online"]
    print("| arapi16 (test: 80 trials, root seed 2) | measured | paper 1 (SoftHand / mixed) | target |")
    print("|---|---|---|---|")
    print(f"| classifier trial accuracy | {_pct(c['trial']['accuracy_pct'])} | 93% / 95% | >= 95% |")
    print(f"| predictor per-step accuracy | {_pct(p['step']['accuracy_pct'])} | 85.8% / 90.6% | |")
    print(f"| failures detected before the drop | {_pct(f['detected_before_drop_pct'])} ({f['n']} failures) | - / 100% | >= 95% |")
    print(f"| mean anticipation (median) | {_s(f['mean_anticipation_s'])} ({_s(f['median_anticipation_s'])}) | - / 1.96 s | >= 1.96 s |")
    print(f"| false alarms on success trials | {_pct(s['false_alarm_pct'])} ({s['n']} successes) | - / 16.7% | <= 10% |")
    print(f"| online: streaming / windowed agreement | {_pct(o['streaming_agreement_pct'])} of {o['n_decisions']} | | >= 99% |")
    test = load_dataset(DATA / "arapi2020_test.h5")
    for kind, is_kind in (("tethered", lambda o: "pyramid" not in o), ("pyramid (never lifted)", lambda o: "pyramid" in o)):
        rows = [r for r in p["per_trial"] if r["class2"] == "failure" and is_kind(test.trial(r["trial"]).meta["object"])]
        ant = [r["anticipation_s"] for r in rows if "anticipation_s" in r]
        print(f"| ... {kind} failures: detected before the drop, mean anticipation | "
              f"{_pct(100.0 * np.mean([r['detected_before_drop'] for r in rows]))} of {len(rows)}, "
              f"{_s(float(np.mean(ant)) if ant else None)} | | |")
    print()
    print("| averta17 GRU (test: root seed 2) | Delta 1 s | Delta 2 s | Delta 3 s |")
    print("|---|---|---|---|")
    g = {d: _load(f"softhand-averta17-gru{d}") for d in (1, 2, 3)}
    row = lambda label, fn: print(f"| {label} | " + " | ".join(fn(g[d]) for d in (1, 2, 3)) + " |")  # noqa: E731
    row("test segments", lambda r: str(r["n_items"]))
    row("3-class test accuracy (paper 87 / 84 / 76%)", lambda r: _pct(r["sequence"]["accuracy_pct"]))
    row("majority-class rate", lambda r: _pct(100.0 * max(map(sum, r["sequence"]["confusion"])) / r["n_items"]))
    row("online: streaming / windowed agreement", lambda r: _pct(r["online"]["streaming_agreement_pct"]))
    row("online: failures triggered before the drop", lambda r: _pct(r["online"]["failures_triggered_before_drop_pct"]))
    row("online: ... with the right class", lambda r: _pct(r["online"]["failures_triggered_right_class_pct"]))
    row("online: mean trigger lead", lambda r: _s(r["online"]["mean_trigger_lead_s"]))
    row("online: false triggers on successes", lambda r: _pct(r["online"]["successes_false_trigger_pct"]))
    row("online trial accuracy (paper about 78%)", lambda r: _pct(r["online"]["online_trial_accuracy_pct"]))
    print()
    before, after = _load("unseen-gru1-before"), _load("unseen-gru1-after")
    print("| unseen objects: everyday protocol, 10 objects never trained on | before fine-tuning | after |")
    print("|---|---|---|")
    print(f"| GRU Delta 1 s, 3-class accuracy ({before['n_items']} segments) | "
          f"{_pct(before['sequence']['accuracy_pct'])} | {_pct(after['sequence']['accuracy_pct'])} |")
    for k, cls in enumerate(before["classes"]):
        print(f"| ... {cls} row (% of that class correct) | {_pct(before['sequence']['confusion_row_pct'][k][k])} | "
              f"{_pct(after['sequence']['confusion_row_pct'][k][k])} |")
    print(f"| online trial accuracy | {_pct(before['online']['online_trial_accuracy_pct'])} | "
          f"{_pct(after['online']['online_trial_accuracy_pct'])} |")


if __name__ == "__main__":
    main()
