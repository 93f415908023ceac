"""The leaderboards as a static web site (``softgrasp leaderboard render --html DIR``).

``DIR/index.html`` lists the tasks; ``DIR/<task>.html`` holds the task's spec, a sortable
table of its entries (every metric with its 95 % interval, each entry's spec version,
commit, date and package versions), the groups' means and an inline SVG plot (matplotlib) of every
metric's values and intervals. Plain HTML, one small script (``leaderboard.js``: click a
header to sort) and a style sheet, copied beside the pages with the results JSON Schema:
nothing is fetched from elsewhere. Every text from a results file is HTML-escaped, and
the same results render to the same bytes.
"""

from __future__ import annotations

import html
import io
import json
import pathlib
import urllib.parse
from typing import Any

from softgrasp_gym.io import atomic_write_text, check_writable
from softgrasp_gym.leaderboard import RESULTS_SCHEMA, Table, fmt_metric

ASSETS = pathlib.Path(__file__).with_name("leaderboard_assets")
SCRIPT = "leaderboard.js"
STYLE = "leaderboard.css"


def _e(value: Any) -> str:
    return html.escape(str(value), quote=True)


def _page(title: str, body: list[str]) -> str:
    return "\n".join([
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{_e(title)}</title>",
        '<link rel="icon" href="data:,">',
        f'<link rel="stylesheet" href="{STYLE}">',
        f'<script src="{SCRIPT}" defer></script>',
        "</head>",
        "<body>",
        *body,
        "</body>",
        "</html>",
        "",
    ])  # fmt: skip


def _cell(text: str, value: Any, number: bool = False, title: str | None = None) -> str:
    """A ``<td>`` showing ``text`` (HTML) and sorting by ``value``."""
    attributes = ' class="number"' if number else ""
    attributes += f' data-value="{_e(value)}"'
    if title is not None:
        attributes += f' title="{_e(title)}"'
    return f"<td{attributes}>{text}</td>"


def _metric_cell(entry: dict[str, Any]) -> str:
    if entry["value"] is None:  # no episode counts for this metric
        return _cell("n/a", "", number=True, title="no episode counts for this metric")
    value, (low, high) = entry["value"], entry["ci95"]
    n = f'<span class="ci">n={entry["n"]}</span>' if "n" in entry else ""
    return _cell(f'{value:.3f}<span class="ci">[{low:.3f}, {high:.3f}]</span>{n}', repr(float(value)), number=True,
                 title=fmt_metric(entry))


def entries_table(table: Table) -> list[str]:
    """The sortable ``<table>`` of a task's entries, in rank order."""
    spec = table.spec
    headers = [("rank", "number"), ("entry", "text"), ("policy", "text"), ("group", "text")]
    headers += [(f"{m.name} {'↑' if m.direction == 'higher' else '↓'}", "number") for m in spec.metrics]
    headers += [("episodes", "number"), ("spec", "number"), ("commit", "text"), ("created", "text"),
                ("versions", "text")]
    lines = ['<div class="scroll">', '<table class="sortable" id="entries">', "<thead><tr>"]
    lines += [f'<th scope="col" data-type="{kind}">{_e(name)}</th>' for name, kind in headers]
    lines += ["</tr></thead>", "<tbody>"]
    for rank, doc in [*enumerate(table.ranked, 1), *(("ref", doc) for doc in table.references)]:
        versions = f"{doc['versions']['softgrasp-gym']} / MuJoCo {doc['versions']['mujoco']}"
        cells = [
            _cell(str(rank), rank if rank != "ref" else len(table.docs) + 1, number=True,
                  title="privileged reference, not ranked" if rank == "ref" else None),
            _cell(_e(doc["entry"]), doc["entry"]),
            _cell(f"<code>{_e(doc['policy'])}</code>", doc["policy"]),
            _cell(_e(doc["group"] or ""), doc["group"] or ""),
            *(_metric_cell(doc["metrics"][m.name]) for m in spec.metrics),
            _cell(str(doc["episodes"]), doc["episodes"], number=True),
            _cell(f"v{doc['spec_version']}", doc["spec_version"], number=True),
            _cell(f"<code>{_e(doc['commit'][:8])}</code>", doc["commit"], title=doc["commit"]),
            _cell(_e(doc["created"][:10]), doc["created"], title=doc["created"]),
            _cell(_e(versions), versions, title=json.dumps(doc["versions"], sort_keys=True)),
        ]
        lines.append(f'<tr data-entry="{_e(doc["entry"])}">' + "".join(cells) + "</tr>")
    lines += ["</tbody>", "</table>", "</div>"]
    return lines


def groups_table(table: Table) -> list[str]:
    """Mean +- sd of the entries of each group (none if no entry has a group)."""
    groups = table.groups()
    if not groups:
        return []
    names = [m.name for m in table.spec.metrics]
    lines = ["<h2>Groups</h2>", '<p class="note">Entries of one method over training seeds: mean &plusmn; sd '
             "of the entries' values.</p>", '<table class="sortable" id="groups">', "<thead><tr>",
             '<th scope="col" data-type="text">group</th>', '<th scope="col" data-type="number">entries</th>']
    lines += [f'<th scope="col" data-type="number">{_e(name)}</th>' for name in names]
    lines += ["</tr></thead>", "<tbody>"]
    for name, (count, stats) in groups.items():
        cells = [_cell(_e(name), name), _cell(str(count), count, number=True)]
        cells += [_cell("n/a", "", number=True) if stats[n] is None else
                  _cell(f"{stats[n][0]:.3f} &plusmn; {stats[n][1]:.3f}", repr(stats[n][0]), number=True) for n in names]
        lines.append("<tr>" + "".join(cells) + "</tr>")
    lines += ["</tbody>", "</table>"]
    return lines


def metrics_svg(table: Table) -> str:
    """One panel per metric: each entry's value and 95 % interval, entries in rank order."""
    import matplotlib
    from matplotlib.figure import Figure

    spec, docs = table.spec, table.docs
    with matplotlib.rc_context({"svg.fonttype": "none", "svg.hashsalt": "softgrasp-leaderboard", "font.size": 9}):
        figure = Figure(figsize=(2.6 * len(spec.metrics) + 1.5, 0.32 * max(len(docs), 1) + 1.2), layout="constrained")
        axes = figure.subplots(1, len(spec.metrics), sharey=True, squeeze=False)[0]
        ys = list(range(len(docs)))
        for ax, metric in zip(axes, spec.metrics):
            shown = [(y, d["metrics"][metric.name]) for y, d in zip(ys, docs) if d["metrics"][metric.name]["value"] is not None]
            values = [m["value"] for _, m in shown]
            lows = [m["value"] - m["ci95"][0] for _, m in shown]
            highs = [m["ci95"][1] - m["value"] for _, m in shown]
            ax.errorbar(values, [y for y, _ in shown], xerr=[lows, highs], fmt="o", markersize=4, capsize=2, color="#2f5f98")
            arrow = "higher is better" if metric.direction == "higher" else "lower is better"
            ax.set_title(f"{metric.name}\n({arrow})")
            ax.grid(axis="x", alpha=0.3)
        axes[0].set_yticks(ys, [d["entry"] for d in docs])
        axes[0].invert_yaxis()
        buffer = io.StringIO()
        figure.savefig(buffer, format="svg", metadata={"Date": None})
    text = buffer.getvalue()
    return text[text.index("<svg"):].strip()


def task_page(table: Table) -> str:
    spec = table.spec
    metrics = ", ".join(f"{m.name} ({m.direction} is better, {m.kind})" for m in spec.metrics)
    body = [
        '<p><a href="index.html">&larr; all tasks</a></p>',
        f"<h1>{_e(spec.task)}</h1>",
        "<ul>",
        f"<li>spec v{spec.spec_version}, env <code>{_e(spec.env_id)}</code>, env options "
        f"<code>{_e(json.dumps(spec.env_options, sort_keys=True))}</code></li>",
        f"<li>{spec.episodes} episodes, seeds spawned from root seed {spec.root_seed}; objects "
        f"<code>{_e(spec.object_split['name'])}</code>: {_e(', '.join(spec.object_split['objects']))}</li>",
        f"<li>metrics: {_e(metrics)}; ranked by {_e(spec.primary)}</li>",
        "</ul>",
        '<p class="note">Values are means over the episodes with 95 % confidence intervals in brackets '
        "(Wilson for rates, seeded percentile bootstrap for means). Click a column header to sort.</p>",
        *entries_table(table),
        *groups_table(table),
        "<h2>Metrics</h2>",
        f'<figure id="metrics-plot">{metrics_svg(table) if table.docs else "<p>No entries yet.</p>"}</figure>',
        '<p class="note">Generated by <code>softgrasp leaderboard render --html</code> from the results files, '
        'each checked against the <a href="leaderboard_schema.json">results JSON Schema</a>.</p>',
    ]
    return _page(f"{spec.task} leaderboard", body)


def index_page(tables: list[Table]) -> str:
    rows = []
    for table in tables:
        spec, href = table.spec, urllib.parse.quote(f"{table.spec.task}.html")
        best = table.ranked[0] if table.ranked else None
        leader = f"{_e(best['entry'])} ({fmt_metric(best['metrics'][spec.primary])})" if best else ""
        rows.append(f'<tr><td><a href="{href}">{_e(spec.task)}</a></td><td><code>{_e(spec.env_id)}</code></td>'
                    f'<td class="number">v{spec.spec_version}</td><td class="number">{spec.episodes}</td>'
                    f'<td class="number">{len(table.docs)}</td><td>{_e(spec.primary)}</td><td>{leader}</td></tr>')
    body = ["<h1>softgrasp-gym leaderboards</h1>", "<table>",
            "<thead><tr><th>task</th><th>env</th><th>spec</th><th>episodes</th><th>entries</th>"
            "<th>ranked by</th><th>first</th></tr></thead>", "<tbody>", *rows, "</tbody>", "</table>"]
    return _page("softgrasp-gym leaderboards", body)


def write_site(tables: list[Table], directory: str | pathlib.Path) -> pathlib.Path:
    """Write ``index.html``, one page per task and the assets into ``directory``, each file
    atomically; every page is built before the first is written. Returns ``directory``.

    Raises:
        OutputError: ``directory`` is a file or cannot be written (a ``ValueError``).
    """
    directory = check_writable(directory, directory=True)
    pages = {f"{table.spec.task}.html": task_page(table) for table in tables}
    pages["index.html"] = index_page(tables)
    for name in (SCRIPT, STYLE):
        pages[name] = (ASSETS / name).read_text()
    pages["leaderboard_schema.json"] = RESULTS_SCHEMA.read_text()
    for name, text in pages.items():
        atomic_write_text(directory / name, text)
    return directory
