"""The results pages' tables, generated from saved results: the report's sections in the
snapshot ``docs/_data/report.json`` (``docs/tools/snapshot_results.py`` refreshes it from
``make report``) and the benchmarks' JSON files (``benchmarks/results/*.json`` written by
``make bench``, else the snapshot in ``docs/_data/bench/``)."""

from __future__ import annotations

import json
from pathlib import Path

from beamcheck_docs.markdown import code, error, escape, fragment, number, table

#: The cross-check sections of the report, and what each compares.
CROSSCHECK_TITLES = {
    "crosscheck_0.20": "0.20 g RMS",
    "crosscheck_0.15": "0.15 g RMS",
    "crosscheck_0.25": "0.25 g RMS",
    "crosscheck_0.20_no_gravity": "0.20 g RMS without gravity",
}
STUDY_TITLES = {
    "frc_vs_N": "The 0.20 g modal branch against N: the fold frequency and the "
    "tip maxima at the peak",
    "dt": "Newmark time step: the tip values after four large-amplitude forcing periods (N = 1)",
}


def load_snapshot(path: Path) -> dict:
    """The saved report sections ({"git_commit", "sections", ...}); empty sections when
    there is no snapshot."""
    if not path.exists():
        return {"git_commit": None, "sections": {}}
    return json.loads(path.read_text())


def provenance(snapshot: dict) -> str:
    commit = snapshot.get("git_commit") or "unknown"
    dirty = " (with uncommitted changes)" if snapshot.get("git_dirty") else ""
    return (
        f"Computed by `make report` (default settings) at commit {code(commit[:12])}"
        f"{dirty}; refreshed with `python docs/tools/snapshot_results.py`."
    )


def _side(entry: dict) -> str:
    """A limit with its error bar."""
    value, err = entry.get("value"), entry.get("error")
    return number(value) if err is None else f"{number(value)} ± {error(err)}"


def _settings(settings: dict) -> str:
    return (
        f"Modal side: N = {', '.join(map(str, settings['modal_N']))}, harmonic balance "
        f"H = {settings['modal_n_harmonics']} (H-check {settings['modal_n_harmonics_check']}). "
        f"FE side: {', '.join(map(str, settings['fem_n_el']))} Simo-Reissner elements "
        f"of order {settings['fem_order']}, H = {settings['fem_n_harmonics']} (H-check "
        f"{settings['fem_n_harmonics_check']}), stiffness check EA x "
        f"{number(settings['fem_stiffness_check'])}."
    )


def crosscheck_table(data: dict) -> str:
    """One cross-check: each row's limits with their error bars, the difference, the
    combined error and the tolerance (relative to the modal limit), the verdict and the FE
    effect of extension and shear."""
    rows = []
    for row in data["rows"]:
        modal, fem = row["modal"], row["fem"]
        scale = abs(modal["value"]) if modal.get("value") else None
        combined = row.get("combined_error")
        effect = fem.get("extensibility")
        rows.append(
            (
                code(row["quantity"]),
                _side(modal),
                _side(fem),
                error(row.get("relative_difference")),
                error(combined / scale) if combined is not None and scale else "-",
                error(row["tolerance"]),
                f"**{row['verdict']}**",
                error(-effect / scale) if effect is not None and scale else "-",
            )
        )
    verdicts = [r["verdict"] for r in data["rows"]]
    counts = ", ".join(
        f"{verdicts.count(v)} {v}" for v in ("agree", "disagree", "unresolved") if v in verdicts
    )
    head = (
        "quantity",
        "modal limit",
        "FE limit",
        "relative difference",
        "combined error",
        "tolerance",
        "verdict",
        "FE ext./shear effect",
    )
    failures = "".join(f"\n\nFailed point: {escape(f)}" for f in data.get("failures", []))
    return f"{_settings(data['settings'])} Verdicts: {counts}.\n\n" + table(head, rows) + failures


def resolutions_table(data: dict) -> str:
    rows = [
        (
            code(r["quantity"]),
            escape(r["modal"].get("resolution", "")),
            escape(r["fem"].get("resolution", "")),
        )
        for r in data["rows"]
    ]
    return table(("quantity", "modal limit from", "FE limit from"), rows)


def crosscheck_page(snapshot: dict) -> str:
    parts = [provenance(snapshot)]
    found = False
    for name, title in CROSSCHECK_TITLES.items():
        data = snapshot["sections"].get(name)
        if data is None:
            continue
        found = True
        parts += [
            f"## {title}",
            crosscheck_table(data),
            f"### How each limit was obtained ({title})",
            resolutions_table(data),
        ]
    if not found:
        parts.append("No cross-check is saved in the snapshot.")
    return fragment(*parts)


def sequences_table(data: dict, side: str, axis: str, limit: str = "limit") -> str:
    """The values of every cross-check quantity at each resolution of one side (to 9
    digits, so that the table fits), with the limit and its status."""
    entries = data[side]
    levels = sorted({int(k) for e in entries.values() for k in e.get("sequence", {})})
    rows = [
        (
            code(name),
            *(number(e.get("sequence", {}).get(str(n)), 9) for n in levels),
            number(e.get("value")),
            e.get("status", "-"),
        )
        for name, e in entries.items()
    ]
    return table(("quantity", *(f"{axis} = {n}" for n in levels), limit, "status"), rows)


def study_tables(study: dict) -> str:
    """A convergence study: its values by resolution, then the observed order and the
    Richardson extrapolation of each quantity."""
    key = study["resolution_key"]
    quantities = [k for k in study["rows"][0] if k not in (key, "h")]
    values = table(
        (key, *map(code, quantities)),
        [(r[key], *(number(r.get(q)) for q in quantities)) for r in study["rows"]],
    )
    summary = []
    for q in quantities:
        ex = study["extrapolated"].get(q, {})
        summary.append(
            (
                code(q),
                number(study["observed_order"].get(q), 3),
                number(ex.get("value"), 12),
                error(ex.get("error_estimate")),
                escape(ex.get("message", "")),
            )
        )
    return (
        values
        + "\n"
        + table(
            ("quantity", "observed order", "Richardson limit", "error estimate", "assessment"),
            summary,
        )
    )


def frequency_tables(freq: dict) -> str:
    exact_g, exact_0 = freq["exact_gravity"][0], freq["exact_no_gravity"][0]
    modal = [
        (
            r["N"],
            number(r["gravity"][0]),
            error(r["gravity"][0] / exact_g - 1),
            number(r["no_gravity"][0]),
            error(r["no_gravity"][0] / exact_0 - 1),
        )
        for r in freq["modal"]
    ]
    paper = freq["paper"]
    head = (
        "N",
        "omega_1 with gravity",
        "relative error",
        "omega_1 without gravity",
        "relative error",
    )
    return (
        f"Exact: {number(exact_g)} with gravity (heavy-column shooting), {number(exact_0)} "
        f"without (tip-mass frequency equation); the paper's N = 6 model: "
        f"{paper['omega_1_gravity']} and {paper['omega_1_no_gravity']}.\n\n" + table(head, modal)
    )


def fe_frequency_table(freq: dict) -> str:
    exact_g = freq["exact_gravity"]
    rows = [
        (
            r["element"],
            r["n_el"],
            *(f"{number(w, 8)} ({error(w / e - 1)})" for w, e in zip(r["gravity"], exact_g)),
        )
        for r in freq["fem"]
    ]
    return table(("element", "elements", "omega_1 (rel. error)", "omega_2", "omega_3"), rows)


def threshold_table(thr: dict) -> str:
    rows = [
        (
            r["N"],
            number(r["a_x"]),
            number(r["level_g_rms"], 7),
            number(r["Omega"]),
            number(r["Omega_over_omega_1"], 7),
        )
        for r in thr["rows"]
    ]
    return f"The paper's threshold: {thr['paper']} g RMS.\n\n" + table(
        ("N", "a_x", "level [g RMS]", "Omega", "Omega / omega_1"), rows
    )


def convergence_page(snapshot: dict) -> str:
    sections = snapshot["sections"]
    parts = [provenance(snapshot)]
    if "frequencies" in sections:
        parts += ["## Modal omega_1 against N", frequency_tables(sections["frequencies"])]
    if "threshold" in sections:
        parts += [
            "## Instability threshold against N (linear Floquet)",
            threshold_table(sections["threshold"]),
        ]
    for name, study in sections.get("convergence", {}).items():
        parts += [f"## {STUDY_TITLES.get(name, name)}", study_tables(study)]
    cross = sections.get("crosscheck_0.20")
    if cross is not None:
        parts += [
            "## The cross-check's sequences (0.20 g RMS)",
            "### Modal model, against N",
            sequences_table(cross, "modal", "N"),
            "### Finite elements, against the mesh (before the EA extrapolation)",
            sequences_table(cross, "fem", "n_el", "limit (EA -> infinity)"),
        ]
    return fragment(*parts)


def fe_order_tables(study: dict) -> str:
    """One FE benchmark: the errors under p-refinement on two elements and under
    h-refinement at each order, with the observed orders."""
    p_rows = [(r["order"], r["n_unknowns"], error(r["error"])) for r in study["p_refinement"]]
    h_rows = [
        (p, r["n_el"], r["n_unknowns"], error(r["error"]))
        for p, h in study["h_refinement"].items()
        for r in h["rows"]
    ]
    orders = ", ".join(
        f"p = {p}: {number(h['observed_order'], 3)}" for p, h in study["h_refinement"].items()
    )
    res = study["reference_resolution"]
    return (
        f"Reference: the same FE model on {res['n_el']} elements of order "
        f"{res['order']}. Extension and shear (converged FE value against the "
        f"inextensible, unshearable limit): {error(study['extension_and_shear'])}. "
        f"Observed orders under h-refinement (last three meshes): {orders}.\n\n"
        + table(("order p (2 elements)", "unknowns", "error"), p_rows)
        + "\n"
        + table(("order p", "elements", "unknowns", "error"), h_rows)
    )


def fe_accuracy_page(snapshot: dict) -> str:
    sections = snapshot["sections"]
    parts = [provenance(snapshot)]
    for study in sections.get("fe_order", {}).get("studies", []):
        parts += [f"## Benchmark {code(study['benchmark'])}", fe_order_tables(study)]
    if "frequencies" in sections:
        parts += [
            "## FE frequencies by mesh (elements of order 1, with gravity)",
            fe_frequency_table(sections["frequencies"]),
        ]
    return fragment(*parts)


# --- benchmarks ---------------------------------------------------------------------------


def bench_sources(root: Path, docs: Path) -> tuple[list[Path], str]:
    """The benchmark JSON files to show: ``benchmarks/results`` when it has any, else the
    snapshot ``docs/_data/bench``; and which of the two."""
    for folder, label in (
        (root / "benchmarks" / "results", "benchmarks/results"),
        (docs / "_data" / "bench", "docs/_data/bench"),
    ):
        files = sorted(folder.glob("*.json")) if folder.is_dir() else []
        if files:
            return files, label
    return [], ""


def _flatten(value, prefix: str = "") -> list[tuple[str, object]]:
    if isinstance(value, dict):
        return [item for k, v in value.items() for item in _flatten(v, f"{prefix}{k}.")]
    if isinstance(value, list) and value and all(isinstance(v, dict) for v in value):
        return [item for i, v in enumerate(value) for item in _flatten(v, f"{prefix}{i}.")]
    return [(prefix[:-1], value)]


def _cell(value) -> str:
    if isinstance(value, float):
        return number(value, 4)
    if isinstance(value, list):
        return escape(", ".join(_cell(v) for v in value))
    return escape(value)


#: Keys of a benchmark record shown above its figures (any of these names).
BENCH_META = {
    "command": ("command", "cmd"),
    "machine": ("machine", "host"),
    "commit": ("git_commit", "commit"),
}


def _meta(record: dict, names) -> object:
    for source in (record, record.get("provenance", {})):
        for name in names:
            if isinstance(source, dict) and source.get(name) is not None:
                return source[name]
    return None


def bench_section(path: Path, docs: Path) -> str:
    """One benchmark's JSON record: its command, machine and commit, its figure (a PNG
    named by a ``figure`` key, or beside the file with the same stem) and its figures as
    a table of every other entry."""
    record = json.loads(path.read_text())
    title = record.get("benchmark") or record.get("name") or path.stem
    lines = [f"## {escape(title)}", f"From {code(path.name)}."]
    for label, names in BENCH_META.items():
        value = _meta(record, names)
        if value is not None:
            shown = (
                code(value)
                if label != "machine" or not isinstance(value, dict)
                else escape(", ".join(f"{k}: {v}" for k, v in value.items()))
            )
            lines.append(f"- {label}: {shown}")
    figure = record.get("figure")
    png = path.parent / figure if figure else path.with_suffix(".png")
    if png.exists():
        target = docs / "_generated" / "bench" / png.name
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(png.read_bytes())
        lines.append(f"\n![{escape(title)}](bench/{png.name})")
    skip = {n for names in BENCH_META.values() for n in names} | {
        "provenance",
        "figure",
        "benchmark",
        "name",
    }
    rows = [
        (code(k), _cell(v)) for k, v in _flatten({k: v for k, v in record.items() if k not in skip})
    ]
    return "\n".join(lines) + "\n\n" + (table(("figure", "value"), rows) if rows else "")


def performance_page(root: Path, docs: Path) -> str:
    files, source = bench_sources(root, docs)
    if not files:
        return fragment(
            "No benchmark results are saved yet: `make bench` writes them to "
            "`benchmarks/results/*.json`."
        )
    return fragment(
        f"Rendered from {code(source)} ({len(files)} files).",
        *(bench_section(path, docs) for path in files),
    )
