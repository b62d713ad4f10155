"""``report.html``: one self-contained page (figures embedded as data URIs) with the claims table.

Rows of the claims table carry ``class="claim"`` and ``id="claim-<id>"`` and images carry
``data-file="<path>"`` (relative to the report), so tests can check the page against
``claims.json``. Links to the CSV files and logs are relative: they work while the report
stays in its directory.
"""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

CSS = """
body { font: 15px/1.45 system-ui, -apple-system, "Segoe UI", sans-serif; margin: 0 auto; max-width: 1200px;
       padding: 1.5em 2em 4em; color: #222; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; } h2 { margin-top: 2em; border-bottom: 2px solid #ddd; }
h3 { margin-top: 1.6em; }
.meta, .note { color: #555; font-size: 0.9em; }
table { border-collapse: collapse; width: 100%; margin: 0.8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 0.35em 0.5em; vertical-align: top; text-align: left; }
th { background: #f2f2f2; position: sticky; top: 0; }
table.claims { table-layout: fixed; font-size: 0.84em; } table.claims td { overflow-wrap: anywhere; }
table.claims td:first-child { font-size: 0.9em; }
.v { font-weight: 600; display: inline-block; border-radius: 3px; padding: 0.1em 0.4em; }
.holds { background: #d8f0d8; color: #145214; } .does-not-hold { background: #f8d7d4; color: #7a1b12; }
.reported { background: #e8e8e8; color: #444; } .failed, .interrupted, .not-run { background: #ffe5b4; color: #7a4b00; }
.summary span.v { margin-right: 0.4em; font-size: 1.05em; padding: 0.2em 0.6em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #eee; }
figcaption { color: #444; font-size: 0.9em; }
pre.error { background: #fff3e0; padding: 0.6em; white-space: pre-wrap; }
code { font-size: 0.92em; }
"""


#: verdict -> the word after a count in the summary
WORDS = {"holds": "hold", "does not hold": "do not hold", "reported": "reported"}


def _e(x: Any) -> str:
    return html.escape("" if x is None else str(x))


def _cls(verdict: str) -> str:
    return verdict.replace(" ", "-")


def _badge(verdict: str) -> str:
    return f'<span class="v {_cls(verdict)}">{_e(verdict)}</span>'


def _img(root: Path, rel: str) -> str:
    path = root / rel
    if not path.is_file():
        return f'<p class="note">missing figure {_e(rel)}</p>'
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img src="data:image/png;base64,{data}" alt="{_e(rel)}" data-file="{_e(rel)}">'


def render(record: dict[str, Any], stages: list[dict[str, Any]], root: Path) -> str:
    """The page for the run ``record`` (reproduce.json) and its ``stages`` (in the paper's order)."""
    v = record["versions"]
    counts = record["claims"]
    mode = "quick" if record["options"]["quick"] else "full"
    failed, unfinished = record["failed_stages"], record.get("unfinished_stages", [])
    parts = [
        "<!doctype html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>bogie-cosim: the paper's analysis reproduced</title>", f"<style>{CSS}</style></head><body>",
        "<h1>The paper's analysis in bogie-cosim</h1>",
        "<p><em>The mechanism of drive system flexible suspension and its application in locomotives</em>: every "
        "figure regenerated in our model, and each claim of the paper beside our number.</p>",
        f'<p class="meta">{_e(mode)} run started {_e(record["started"])}, {record["wall_s"]:.0f} s wall on '
        f'{_e(record["options"]["workers"])} worker(s); bogie-cosim {_e(v.get("bogie-cosim"))}, commit '
        f'<code>{_e((v.get("git_commit") or "unknown")[:12])}</code>{" (modified)" if v.get("git_dirty") else ""}, '
        f'Python {_e(v["python"])}, numpy {_e(v.get("numpy"))}, scipy {_e(v.get("scipy"))}, fmpy '
        f'{_e(v.get("fmpy"))}; load average {_e(record["load_average"]["start"])} at the start.</p>',
        '<p class="summary">' + " ".join(f'<span class="v {_cls(k)}">{counts[k]} {_e(WORDS[k])}</span>'
                                         for k in counts)
        + (f' &nbsp; {_badge("failed")} stage(s): {_e(", ".join(failed))}' if failed else "")
        + (f' &nbsp; {_badge("not run")} stage(s): {_e(", ".join(unfinished))}' if unfinished else "")
        + ("" if failed or unfinished else " &nbsp; every stage ran")
        + (" &nbsp; (interrupted)" if record.get("interrupted") else "") + "</p>",
        "<p class=\"note\">A verdict applies the stated criterion to our numbers: it says whether the paper's "
        "statement holds <em>in this model</em> (docs/model.md: linear creep with a flange spring, car body fixed for "
        "the bogie, one conicity; the column \"contact model\" names the stages on the worn profile instead, "
        "docs/contact.md §8), not whether the paper is right. Where the paper gives no number the criterion "
        "is ours and stated. "
        + ("The quick run uses coarse grids, one track seed and short runs: read the numbers, not only the "
           "verdicts, and rerun without <code>--quick</code> for the full settings. " if mode == "quick" else "")
        + "Background: docs/track.md §9, docs/drive.md §6, docs/locomotive.md.</p>",
        "<h2 id=\"claims\">Claims</h2>", _claims_table(stages),
        "<h2 id=\"stages\">Stages</h2>", _stages_table(stages),
    ]
    for s in stages:
        parts.append(_section(s, root))
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _claims_table(stages: list[dict[str, Any]]) -> str:
    rows = ['<table class="claims"><colgroup><col style="width:8%"><col style="width:5%"><col style="width:17%">'
            '<col style="width:19%"><col style="width:11%"><col style="width:7%"><col style="width:7%">'
            '<col style="width:15%"><col style="width:11%"></colgroup>'
            "<thead><tr><th>#</th><th>fig.</th><th>paper's claim</th><th>our result</th>"
            "<th>criterion</th><th>contact model</th><th>verdict</th><th>why</th>"
            "<th>operating point (v / v_crit)</th></tr></thead><tbody>"]
    for s in stages:
        for c in s["verdicts"]:
            rows.append(f'<tr class="claim" id="claim-{_e(c["id"])}" data-verdict="{_e(c["verdict"])}">'
                        f'<td><a href="#stage-{_e(s["name"])}">{_e(c["id"])}</a></td><td>{_e(c["figure"])}</td>'
                        f'<td>{_e(c["paper"])}</td><td>{_e(c["ours"])}</td><td>{_e(c["criterion"])}</td>'
                        f'<td class="contact">{_e(c.get("contact") or "conicity")}</td>'
                        f'<td>{_badge(c["verdict"])}</td><td>{_e(c["explanation"])}</td>'
                        f'<td>{_e(c.get("operating_point") or "—")}</td></tr>')
        if s["status"] != "ok":
            rows.append(f'<tr class="stage-missing"><td><a href="#stage-{_e(s["name"])}">{_e(s["name"])}</a></td>'
                        f'<td colspan="5">{_e(s["title"])}: no claims, the stage {_e(s["status"])}</td>'
                        f'<td>{_badge(s["status"])}</td><td>{_e(s["error"] or "")}</td></tr>')
    rows.append("</tbody></table>")
    return "\n".join(rows)


def _stages_table(stages: list[dict[str, Any]]) -> str:
    rows = ["<table><thead><tr><th>stage</th><th>what</th><th>status</th><th>wall, s</th><th>claims</th>"
            "<th>log</th></tr></thead><tbody>"]
    for s in stages:
        wall = "" if s["wall_s"] is None else f"{s['wall_s']:.1f}"
        log = f'<a href="{_e(s["log"])}">log</a>' if s.get("log") else ""
        rows.append(f'<tr><td><a href="#stage-{_e(s["name"])}">{_e(s["name"])}</a></td><td>{_e(s["title"])}</td>'
                    f'<td>{_badge(s["status"])}</td><td>{wall}</td><td>{len(s["verdicts"])}</td><td>{log}</td></tr>')
    rows.append("</tbody></table>")
    return "\n".join(rows)


def _section(s: dict[str, Any], root: Path) -> str:
    out = [f'<h3 id="stage-{_e(s["name"])}">{_e(s["title"])} <small>({_e(s["name"])})</small></h3>']
    if s["status"] != "ok":
        out.append(f'<p>{_badge(s["status"])}</p>')
        if s.get("error"):
            out.append(f'<pre class="error">{_e(s["error"])}</pre>')
    out += [f'<p class="note">{_e(n)}</p>' for n in s["notes"]]
    for f in s["figures"]:
        out.append(f'<figure>{_img(root, f["path"])}<figcaption>{_e(f["caption"])}</figcaption></figure>')
    if s["data"]:
        out.append('<p class="note">Data: ' + ", ".join(f'<a href="{_e(d)}">{_e(Path(d).name)}</a>'
                                                       for d in s["data"]) + "</p>")
    return "\n".join(out)
