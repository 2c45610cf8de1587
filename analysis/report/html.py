"""The small HTML pieces every report page uses: the page frame, number
formatting and tables."""

from __future__ import annotations

import html

__all__ = ["fmt", "page", "table"]

_CSS = ("body{font-family:sans-serif;max-width:980px;margin:2em auto;color:#222}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:3px 8px;"
        "text-align:right}td{white-space:nowrap}th{background:#f3f3f3}td.l,th.l{text-align:left}img{max-width:100%}"
        ".note{color:#8a4b00}td small{color:#666}"
        ".wide{overflow-x:auto;max-width:100%}")


def fmt(v) -> str:
    """A cell: '-' for None, 4 significant digits for floats, escaped text otherwise."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return "-" if v != v else f"{v:.4g}"
    return html.escape(str(v))


def page(title: str, body: str) -> str:
    return (f"<!doctype html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>{_CSS}</style></head><body><h1>{html.escape(title)}</h1>{body}"
            "</body></html>\n")


def table(headers, rows, raw_first: bool = False, raw: bool = False) -> str:
    """A table; the first cell of each row is left-aligned (and taken as HTML if
    ``raw_first``); with ``raw`` every text cell is HTML the caller escaped."""
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in headers)

    def cell(v):
        return v if raw and isinstance(v, str) else fmt(v)
    body = ""
    for r in rows:
        r = list(r)
        first = r[0] if raw_first or raw else fmt(r[0])
        body += (f"<tr><td class='l'>{first}</td>"
                 + "".join(f"<td>{cell(v)}</td>" for v in r[1:]) + "</tr>")
    return f"<div class='wide'><table><tr>{head}</tr>{body}</table></div>"
