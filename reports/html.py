"""The report's HTML: jinja2 templates (package data, ``templates/``) with autoescape on.

Sections compute a context (:meth:`pushpose.reports.base.Section.get_context`) and render it
with :func:`render`; every value a template prints is escaped unless a template marks it
otherwise (only the section bodies, HTML rendered by these same templates, are). The page
shell is ``page.html.j2``, with the inline stylesheet ``report.css``: no external
resources, no scripts.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from functools import cache
from typing import Any

__all__ = ["fmt", "page", "render"]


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


def _finite(value: Any) -> bool:
    try:
        return math.isfinite(float(value))
    except (TypeError, ValueError):
        return False


@cache
def environment():
    """The report's jinja2 environment: package templates, autoescape, undefined is an error."""
    import jinja2

    env = jinja2.Environment(
        loader=jinja2.PackageLoader("pushpose.reports", "templates"),
        autoescape=True,
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=False,
    )
    env.filters["fmt"] = fmt
    env.tests["finite"] = _finite
    env.tests["mapping"] = lambda v: isinstance(v, Mapping)
    env.tests["sequence_value"] = lambda v: isinstance(v, list | tuple)
    return env


def render(template: str, /, **context: Any) -> str:
    """Render ``templates/<template>`` with ``context`` (autoescaped) to a string."""
    return environment().get_template(template).render(**context)


def markup(html: str):
    """Mark ``html`` (produced by :func:`render`) as safe to insert into another template."""
    from markupsafe import Markup

    return Markup(html)


def page(title: str, subtitle: str, toc: Sequence[tuple[str, str]], sections: Sequence[Any]) -> str:
    """The whole document: header, a sticky table of contents, the rendered sections
    (objects with ``id``, ``title`` and ``html``, the body as HTML)."""
    return render(
        "page.html.j2",
        title=title,
        subtitle=subtitle,
        toc=list(toc),
        sections=[{"id": s.id, "title": s.title, "html": markup(s.html)} for s in sections],
    )
