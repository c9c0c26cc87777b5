"""Formatting a validation report: a terminal table, and a self-contained
HTML file with the plots embedded as PNG (matplotlib, Agg backend)."""

from __future__ import annotations

import base64
import html
import io

import numpy as np

from ecompass.text import printable
from ecompass.validate import ValidationReport


def _f(x, digits=3):
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if not np.isfinite(x):
        return "inf"
    return f"{x:.{digits}g}"


def _other(r) -> str:
    m = r.metrics
    if not m:
        return ""
    if r.kind == "calibration":
        dip = (
            f", dip std {_f(m['raw_dip_std_deg'])} -> {_f(m['dip_std_deg'])}"
            if "dip_std_deg" in m
            else ""
        )
        return (
            f"dV {_f(m.get('hard_iron_error_ut'))} uT, soft {_f(m.get('soft_iron_error'))}, "
            f"{'accepted' if m.get('accepted') else 'rejected'} "
            f"({m.get('motion') or m.get('coverage')}){dip}"
        )
    parts = []
    if "roll_rms_deg" in m:
        parts.append(f"roll {_f(m['roll_rms_deg'])}")
    if "pitch_rms_deg" in m:
        parts.append(f"pitch {_f(m['pitch_rms_deg'])}")
    if m.get("degenerate"):
        parts.append(f"degenerate {m['degenerate_flagged']}/{m['degenerate']} flagged")
    if m.get("false_flags"):
        parts.append(f"{m['false_flags']} false flags")
    if "expected_heading_rms_deg" in m:  # measured against what the noise alone implies
        parts.append(
            f"expected {_f(m['expected_heading_rms_deg'])} (x{_f(m['heading_rms_ratio'])})"
        )
    if "disturbed" in m:
        parts.append(f"disturbed {m['disturbed']} (hdg RMS {_f(m['disturbed_heading_rms_deg'])})")
    return ", ".join(parts)


def _cells(r) -> tuple:
    """One scenario's row, as text, for the table and the HTML report."""
    m = r.metrics
    return (
        r.name,
        r.kind,
        r.frame,
        _f(m.get("heading_rms_deg")),
        _f(m.get("heading_p99_deg")),
        _f(m.get("heading_max_deg")),
        _other(r),
        "PASS" if r.passed else "FAIL",
    )


def text_table(rep: ValidationReport) -> str:
    # names and commands are the user's text: escaped before the widths count
    rows = [("scenario", "kind", "frame", "hdg RMS", "hdg p99", "hdg max", "details", "result")]
    rows += [tuple(map(printable, _cells(r))) for r in rep.results]
    widths = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
    lines = [
        printable(
            f"ecompass validate: {len(rep.results)} scenarios (eCompass: "
            f"{rep.algorithms['ecompass']}; calibration: "
            f"{rep.algorithms['calibration']}); heading errors in deg"
        )
    ]
    for row in rows:
        lines.append("  ".join(c.ljust(w) for c, w in zip(row, widths)).rstrip())
    fails = rep.failures
    if fails:
        lines.append("")
        lines.append("failures:")
        lines += [f"  {printable(f)}" for f in fails]
    lines.append(f"{len(rep.results) - rep.n_failed} passed, {rep.n_failed} failed")
    return "\n".join(lines) + "\n"


# ---- HTML ---------------------------------------------------------------------------


def _plot_text(name: str) -> str:
    """A name as matplotlib draws it literally: '$' would start mathtext (and
    a name like 'a$^{$' fail to parse)."""
    return printable(name).replace("$", r"\$")


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90, bbox_inches="tight")
    import matplotlib.pyplot as plt

    plt.close(fig)
    return "data:image/png;base64," + base64.b64encode(buf.getvalue()).decode("ascii")


def _figures(rep: ValidationReport) -> list[tuple]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figs = []
    for frame in ("ned", "android", "win8"):
        res = [r for r in rep.results if r.kind == "ecompass" and r.frame == frame and r.plot]
        if not res:
            continue
        fig, ax = plt.subplots(1, 2, figsize=(10, 3.2))
        for r in res:
            p = r.plot
            ax[0].plot(
                p["true_heading_deg"], p["heading_error_deg"], ".", ms=2, label=_plot_text(r.name)
            )
            ax[1].plot(p["tilt_deg"], p["heading_error_deg"], ".", ms=2)
        ax[0].set_xlabel("true heading (deg)")
        ax[1].set_xlabel("tilt (deg)")
        for a in ax:
            a.set_ylabel("heading error (deg)")
            a.grid(alpha=0.3)
        ax[0].legend(fontsize=6, markerscale=4, loc="upper right")
        fig.suptitle(f"eCompass heading error, {frame}")
        figs.append((f"Heading error against true heading and tilt: {frame}", _png(fig)))
    cals = [r for r in rep.results if r.kind == "calibration" and r.plot]
    for r in cals:
        p = r.plot
        fig, ax = plt.subplots(1, 4, figsize=(13, 3.2))
        b = float(p["field_ut"][0])
        t = np.linspace(0, 2 * np.pi, 200)
        for k, (i, j) in enumerate(((0, 1), (0, 2), (1, 2))):
            ax[k].plot(p["raw_ut"][:, i], p["raw_ut"][:, j], ".", ms=2, label="raw")
            ax[k].plot(
                p["calibrated_ut"][:, i], p["calibrated_ut"][:, j], ".", ms=2, label="calibrated"
            )
            if np.all(np.isfinite(p["inv_soft_iron"])) and np.isfinite(b):
                # the fitted ellipsoid's section through V: b = V + W B u on |u| = 1
                w = np.linalg.inv(p["inv_soft_iron"])
                u = np.zeros((3, t.size))
                u[i], u[j] = np.cos(t), np.sin(t)
                e = p["hard_iron_ut"][:, None] + w @ (b * u)
                ax[k].plot(e[i], e[j], "-", lw=1, color="k", label="fitted")
                ax[k].plot(b * np.cos(t), b * np.sin(t), "--", lw=0.8, color="gray")
            ax[k].set_xlabel("xyz"[i] + " (uT)")
            ax[k].set_ylabel("xyz"[j] + " (uT)")
            ax[k].set_aspect("equal", "datalim")
        ax[0].legend(fontsize=6, markerscale=4)
        res = np.linalg.norm(p["calibrated_ut"], axis=1) - b
        ax[3].hist(res[np.isfinite(res)], bins=40)
        ax[3].set_xlabel("|Bc| - B (uT)")
        ax[3].set_title("residuals", fontsize=9)
        fig.suptitle(
            f"{_plot_text(r.name)}: {'accepted' if r.metrics.get('accepted') else 'rejected'}, "
            f"heading RMS {_f(r.metrics.get('heading_rms_deg'))} deg"
        )
        figs.append((f"Magnetometer clouds and residuals: {r.name}", _png(fig)))
    return figs


def _views(views: dict[str, str] | None) -> str:
    """The links to the calibration scenarios' 3-D pages (cli_pages.scenario_pages)."""
    if not views:
        return ""
    items = "".join(
        f"<li><a href='{html.escape(page)}'>{html.escape(printable(name))}</a></li>"
        for name, page in views.items()
    )
    return f"<h2>3-D views of the calibration scenarios</h2><ul id='views'>{items}</ul>"


def html_report(rep: ValidationReport, views: dict[str, str] | None = None) -> str:
    rows = [
        f"<tr class='{'pass' if r.passed else 'fail'}'>"
        + "".join(f"<td>{html.escape(c)}</td>" for c in _cells(r))
        + "</tr>"
        for r in rep.results
    ]
    fails = "".join(f"<li>{html.escape(f)}</li>" for f in rep.failures) or "<li>none</li>"
    figs = "".join(
        f"<h2>{html.escape(title)}</h2><img alt='{html.escape(title)}' src='{src}'>"
        for title, src in _figures(rep)
    )
    n_fail = rep.n_failed
    verdict = "PASS" if rep.passed else "FAIL"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>ecompass validation: {verdict}</title>
<style>
body {{ font-family: sans-serif; margin: 2em; color: #222; }}
table {{ border-collapse: collapse; font-size: 13px; }}
td, th {{ border: 1px solid #ccc; padding: 3px 8px; text-align: left; }}
tr.pass td:last-child {{ color: #176b27; font-weight: bold; }}
tr.fail td {{ background: #fde8e8; }} tr.fail td:last-child {{ color: #a11; font-weight: bold; }}
img {{ max-width: 100%; border: 1px solid #eee; margin-bottom: 1em; }}
.verdict {{ font-size: 1.4em; font-weight: bold; color: {"#176b27" if rep.passed else "#a11"}; }}
</style></head><body>
<h1>ecompass validation</h1>
<p class="verdict" id="verdict">{verdict}: {len(rep.results) - n_fail} passed, {n_fail} failed</p>
<p>eCompass: {html.escape(rep.algorithms["ecompass"])}; calibration:
{html.escape(rep.algorithms["calibration"])}. Heading errors in degrees.</p>
<p id="provenance">ecompass {html.escape(rep.ecompass_version)}; suite
{html.escape(printable(rep.suite_name))}, SHA-256 {html.escape(rep.suite_sha256)}.</p>
<table><tr><th>scenario</th><th>kind</th><th>frame</th><th>heading RMS</th><th>p99</th>
<th>max</th><th>details</th><th>result</th></tr>
{"".join(rows)}</table>
<h2>Failures</h2><ul>{fails}</ul>
{_views(views)}
{figs}
<script>
/* Marks the page when every image has decoded, for headless checks. */
window.addEventListener("load", function () {{
  var imgs = document.images, ok = 0;
  for (var i = 0; i < imgs.length; ++i) if (imgs[i].complete && imgs[i].naturalWidth > 0) ++ok;
  document.body.setAttribute("data-images", ok + "/" + imgs.length);
}});
</script>
</body></html>
"""
