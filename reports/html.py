"""Small HTML helpers and the page shell (inline CSS; no external resources, no scripts)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from html import escape
from typing import Any

__all__ = ["esc", "figure_html", "fmt", "page", "table"]


def esc(value: Any) -> str:
    """HTML-escaped ``str(value)``."""
    return escape(str(value), quote=True)


def fmt(value: Any, digits: int = 3, scale: float = 1.0, empty: str = "–") -> str:
    """A number with ``digits`` significant digits (after multiplying by ``scale``);
    ``empty`` for None/NaN; other values as text."""
    if value is None:
        return empty
    if isinstance(value, bool):
        return "yes" if value else "no"
    try:
        x = float(value) * scale
    except (TypeError, ValueError):
        return str(value)
    if not math.isfinite(x):
        return empty
    if x == 0:
        return "0"
    if 1e-3 <= abs(x) < 1e5:
        return f"{x:.{digits}g}" if abs(x) < 10**digits else f"{x:.0f}"
    return f"{x:.{max(digits - 1, 1)}e}"


def table(
    header: Sequence[str],
    rows: Iterable[Sequence[str]],
    *,
    cls: str = "",
    row_classes: Sequence[str] | None = None,
    raw: bool = False,
) -> str:
    """An HTML table; cells are escaped unless ``raw`` (then they are HTML already)."""
    head = "".join(f"<th>{h if raw else esc(h)}</th>" for h in header)
    body = []
    for i, row in enumerate(rows):
        rc = f' class="{row_classes[i]}"' if row_classes and row_classes[i] else ""
        cells = "".join(f"<td>{c if raw else esc(c)}</td>" for c in row)
        body.append(f"<tr{rc}>{cells}</tr>")
    c = f' class="{cls}"' if cls else ""
    return f"<table{c}><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"


def figure_html(uri: str, alt: str, caption: str = "", cls: str = "") -> str:
    """An embedded image (a data URI) with an optional caption (HTML)."""
    c = f' class="{cls}"' if cls else ""
    cap = f"<figcaption>{caption}</figcaption>" if caption else ""
    return f'<figure{c}><img src="{uri}" alt="{esc(alt)}">{cap}</figure>'


def definition_list(items: Mapping[str, str]) -> str:
    """A ``<dl>`` of already-rendered HTML values."""
    return "<dl>" + "".join(f"<dt>{esc(k)}</dt><dd>{v}</dd>" for k, v in items.items()) + "</dl>"


CSS = """
:root { --ok: #e5f4e7; --ok-ink: #1d6b2c; --bad: #fbe4e2; --bad-ink: #a61b12;
        --sens: #eeeeee; --ink: #1b1f24; --muted: #5c6670; --rule: #d8dde3; }
* { box-sizing: border-box; }
body { font-family: system-ui, -apple-system, "Segoe UI", Roboto, "Helvetica Neue", Arial,
       sans-serif; color: var(--ink); margin: 0; background: #fafbfc; line-height: 1.45; }
header.top { background: #1f2a36; color: #fff; padding: 14px 28px; }
header.top h1 { margin: 0; font-size: 1.35rem; font-weight: 600; }
header.top p { margin: 4px 0 0; color: #c9d3dd; font-size: 0.9rem; }
nav.toc { background: #fff; border-bottom: 1px solid var(--rule); padding: 6px 28px;
          position: sticky; top: 0; z-index: 10; font-size: 0.88rem; display: flex;
          flex-wrap: wrap; gap: 2px 16px; }
nav.toc a { color: #1f5fa8; text-decoration: none; white-space: nowrap; }
nav.toc a:hover { text-decoration: underline; }
main { max-width: 1180px; margin: 0 auto; padding: 8px 28px 48px; }
section { background: #fff; border: 1px solid var(--rule); border-radius: 6px;
          padding: 6px 20px 16px; margin: 18px 0; scroll-margin-top: 44px; }
h2 { font-size: 1.15rem; margin: 12px 0 8px; border-bottom: 1px solid var(--rule);
     padding-bottom: 4px; }
h3 { font-size: 1rem; margin: 16px 0 6px; }
p.note, figcaption, .muted { color: var(--muted); font-size: 0.86rem; }
figure { margin: 8px 0 14px; }
figure img { max-width: 100%; height: auto; border: 1px solid #eceff2; }
figure.anim img { width: 420px; }
table { border-collapse: collapse; font-size: 0.84rem; font-variant-numeric: tabular-nums; }
th, td { border-bottom: 1px solid var(--rule); padding: 3px 8px; text-align: right;
         vertical-align: top; }
th { background: #eef1f4; font-weight: 600; vertical-align: bottom; }
.wide { overflow-x: auto; }
td.l, th.l { text-align: left; }
table.kv td, table.kv th { text-align: left; }
td.hash code { word-break: break-all; font-size: 0.76rem; }
table.head td:first-child { text-align: left; font-weight: 600; }
table.head td { white-space: nowrap; }
.scroll { max-height: 72vh; overflow: auto; border: 1px solid var(--rule); }
.scroll table { width: 100%; }
.scroll thead th { position: sticky; top: 0; z-index: 2; box-shadow: 0 1px 0 var(--rule); }
tr.next td { border-top: 2px solid #c3cad2; }
tr.pass td { background: var(--ok); }
tr.fail td { background: var(--bad); }
tr.failed td { background: var(--bad); }
tr.sens td { background: var(--sens); color: #444; }
td.over { color: var(--bad-ink); font-weight: 700; }
td.err { text-align: left; color: var(--bad-ink); font-family: ui-monospace, Menlo, Consolas,
         monospace; white-space: pre-wrap; }
td.ev { text-align: left; font-size: 0.78rem; white-space: nowrap; }
.badge { display: inline-block; padding: 1px 8px; border-radius: 10px; font-size: 0.8rem;
         font-weight: 600; }
.badge.pass { background: var(--ok); color: var(--ok-ink); }
.badge.fail { background: var(--bad); color: var(--bad-ink); }
.badge.sens { background: var(--sens); color: #444; }
.verdict { font-size: 1.05rem; margin: 10px 0; }
dl { display: grid; grid-template-columns: max-content 1fr; gap: 3px 16px; margin: 6px 0;
     font-size: 0.88rem; }
dt { font-weight: 600; color: #333; }
dd { margin: 0; overflow-wrap: anywhere; }
code, pre { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 0.82rem; }
pre { background: #f3f5f7; padding: 6px 10px; overflow-x: auto; margin: 2px 0; }
details { margin: 8px 0; }
summary { cursor: pointer; font-weight: 600; }
ul.issues { font-size: 0.88rem; margin: 4px 0; padding-left: 22px; }
.grid2 { display: grid; grid-template-columns: repeat(auto-fit, minmax(460px, 1fr)); gap: 8px; }
"""


def page(title: str, subtitle: str, toc: Sequence[tuple[str, str]], body: str) -> str:
    """The whole document: header, a sticky table of contents, the sections."""
    nav = "".join(f'<a href="#{esc(i)}">{esc(t)}</a>' for i, t in toc)
    return (
        '<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
        '<meta name="viewport" content="width=device-width, initial-scale=1">'
        f"<title>{esc(title)}</title><style>{CSS}</style></head><body>"
        f'<header class="top"><h1>{esc(title)}</h1><p>{subtitle}</p></header>'
        f'<nav class="toc">{nav}</nav><main>{body}</main></body></html>\n'
    )
