"""The self-contained HTML report of ``robomech reproduce``.

Everything user- or thesis-provided is escaped; figures are embedded as base64 PNG so
the page needs neither a server nor the network.
"""

from __future__ import annotations

import base64
from html import escape
from pathlib import Path

from robomech.core.results import atomic_write_text

_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;margin:2rem auto;max-width:1200px;padding:0 1rem;color:#222}
h1{margin-bottom:.2rem} h2{border-bottom:2px solid #ddd;padding-bottom:.2rem;margin-top:2.5rem}
table{border-collapse:collapse;width:100%;font-size:.86rem;margin:.6rem 0}
th,td{border:1px solid #ccc;padding:.3rem .45rem;vertical-align:top;text-align:left}
th{background:#f3f3f3} code{background:#f6f6f6;padding:0 .2rem}
.status{font-weight:600;white-space:nowrap}
.reproduced{color:#17692e;background:#e7f6ea}.differs{color:#8a5300;background:#fff3dd}
.not-reproducible{color:#8b1a1a;background:#fde8e8}.not-implemented{color:#555;background:#efefef}
figure{display:inline-block;margin:.5rem;max-width:48%;vertical-align:top}
figure img{max-width:100%;border:1px solid #ddd} figcaption{font-size:.85rem;color:#444}
.summary span{display:inline-block;margin-right:1rem;padding:.2rem .5rem;border-radius:4px}
.error{background:#fde8e8;border:1px solid #e0a0a0;padding:.5rem;white-space:pre-wrap;font-family:monospace;font-size:.8rem}
.prov{font-size:.8rem;color:#555}
"""


def _img_tag(out_dir: Path, rel: str, caption: str) -> str:
    p = out_dir / rel
    png = p if p.suffix.lower() == ".png" else p.with_suffix(".png")
    if not png.is_file():
        return f"<figure><figcaption>missing figure {escape(rel)}: {escape(caption)}</figcaption></figure>"
    data = base64.b64encode(png.read_bytes()).decode("ascii")
    svg = png.with_suffix(".svg")
    link = f' (<a href="{escape(str(svg.relative_to(out_dir)))}">SVG</a>)' if svg.is_file() else ""
    return (f'<figure><img alt="{escape(caption)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{escape(caption)}{link}</figcaption></figure>")


def render_report(out_dir: Path, records, summary: dict, prov: dict, overview: str | None = None) -> Path:
    """Write ``out_dir/index.html`` and return its path."""
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             "<title>robomech reproduction report</title>", f"<style>{_CSS}</style></head><body>",
             "<h1>robomech: thesis reproduction report</h1>",
             "<p>Each claim of the thesis is set beside robomech's own number, with an honest status: "
             "<b>reproduced</b>, <b>differs</b> (and why), <b>not-reproducible</b> (and why), or "
             "<b>not-implemented</b> (not yet computed by robomech).</p>"]
    by = summary["by_status"]
    parts.append("<p class='summary'>" + "".join(
        f"<span class='{escape(k)}'>{escape(k)}: {v}</span>" for k, v in by.items()) +
        f"<span>total: {summary['n_claims']}</span></p>")
    if overview:
        parts.append(_img_tag(out_dir, overview, "Thesis claims of each study by status"))
    if summary["failed_studies"]:
        parts.append("<div class='error'>Studies that failed: " + escape(", ".join(summary["failed_studies"])) + "</div>")
    parts.append("<h2>Contents</h2><ul>")
    for rec in records:
        s = rec.study
        parts.append(f"<li><a href='#{escape(s.name)}'>{escape(s.title)}</a> (thesis {escape(s.sections)})</li>")
    parts.append("</ul>")
    for rec in records:
        s = rec.study
        parts.append(f"<h2 id='{escape(s.name)}'>{escape(s.title)}</h2>")
        parts.append(f"<p>Thesis {escape(s.sections)}; study <code>{escape(s.name)}</code>, "
                     f"{rec.seconds:.1f} s.</p>")
        if rec.error:
            parts.append(f"<div class='error'>This study failed: {escape(rec.error)}</div>")
        for note in rec.output.notes:
            cls = "error" if note.startswith("Traceback") else ""
            parts.append(f"<p class='{cls}'>{escape(note)}</p>")
        parts.append("<table class='claims'><thead><tr><th>id</th><th>thesis place</th><th>thesis says</th>"
                     "<th>robomech</th><th>status</th><th>explanation</th></tr></thead><tbody>")
        for spec, res in rec.claims:
            parts.append(
                f"<tr><td><code>{escape(spec.id)}</code></td><td>{escape(spec.place)}</td>"
                f"<td>{escape(spec.thesis)}</td><td>{escape(res.value)}</td>"
                f"<td class='status {escape(res.status)}'>{escape(res.status)}</td>"
                f"<td>{escape(res.explanation)}</td></tr>")
        parts.append("</tbody></table>")
        for rel, cap in rec.output.tables:
            parts.append(f"<p>Table: <a href='{escape(rel)}'>{escape(rel)}</a>: {escape(cap)}</p>")
        for rel, cap in rec.output.figures:
            parts.append(_img_tag(out_dir, rel, cap))
    libs = ", ".join(f"{k} {v}" for k, v in prov.get("libraries", {}).items() if v)
    parts.append(f"<h2>Provenance</h2><p class='prov'>robomech {escape(str(prov.get('robomech_version')))}, "
                 f"git {escape(str(prov.get('git_hash')))}, config hash {escape(str(prov.get('config_hash')))}, "
                 f"seed {escape(str(prov.get('seed')))}, Python {escape(str(prov.get('python')))} on "
                 f"{escape(str(prov.get('platform')))}; {escape(libs)}; created {escape(str(prov.get('created_utc')))}.</p>")
    parts.append("</body></html>")
    return atomic_write_text(out_dir / "index.html", "\n".join(parts))
