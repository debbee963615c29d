"""The scene's last result: what an operator made, kept as JSON in
scene.offset_inspector.last_result by the operators (keep_result) and read back as rows by
the panel (result_rows: every result; summary_rows: the count, the worst figures and where,
the figures all share: a few lines for 32 teapot patches, not 288 rows)."""
import json

# figure key -> label, where the key's own words ("cusp_vertices": "Cusp vertices") do not say it
FIGURE_LABELS = {"max_gap": "Gap", "max_crease_deg": "Crease (deg)", "max_error": "Error",
                 "spline_distance": "Distance from surface (sampled)",
                 "spline_distance_percent": "Distance from surface (% of size)",
                 "sampled_spans": "Spans only sampled", "sampled_bound": "Sampled (no certificate)"}


def keep_result(operator, context, records):
    """Keep what `operator` made as the scene's last result and report it.

    records: [(name, {figure key: value})] in order, a value being a number, a text or a list
    of texts (notes: flags); None values and empty lists are left out. The result is kept as
    JSON in scene.offset_inspector.last_result, {"operator": bl_label, "results": [{"name",
    "figures"}]}, which the panel shows (result_rows); the INFO report is the same figures in
    one line."""
    results = [{"name": name, "figures": {key: value for key, value in figures.items()
                                          if value is not None and value != []}}
               for name, figures in records]
    context.scene.offset_inspector.last_result = json.dumps(
        {"operator": operator.bl_label, "results": results})
    kept = context.scene.offset_inspector.last_result
    lines = []
    rows = result_rows(kept)[1]
    if len(rows) > 1:  # the summary: one line of a few figures, however many results
        lines.append(", ".join(f"{label} {value}" for label, value in summary_rows(kept)[1]))
        rows = []
    for name, figures, notes in rows:
        text = ", ".join(f"{label} {value}" for label, value in figures)
        lines.append(f"{name}: {text}" + (f" ({'; '.join(notes)})" if notes else ""))
    operator.report({'INFO'}, f"{operator.bl_label}: {'; '.join(lines)}")


# the figures whose largest value over the results is the worst (errors, bounds, gaps, counts
# of what went wrong), and those whose smallest is (the low end of a painted range)
WORST_HIGHEST = ("certified_bound", "sampled_bound", "max_error", "max_error_to_offset",
                 "max_error_from_offset", "max_gap", "max_crease_deg", "spline_distance",
                 "spline_distance_percent", "sampled_spans", "degenerate_points",
                 "cusp_vertices", "max")
WORST_LOWEST = ("min",)


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def summary_rows(text):
    """(operator label, [(label, value text)]) of a last result, however many results: their
    count; the worst of each figure of WORST_HIGHEST / WORST_LOWEST with the result it is
    from ("0.012 (teapot.07)"); each other figure every result has with one same value; and
    how many results carry notes. ("", []) for an empty or unreadable one."""
    try:
        kept = json.loads(text)
        operator = str(kept["operator"])
        results = [(str(r["name"]), dict(r["figures"])) for r in kept["results"]]
    except (ValueError, TypeError, KeyError, AttributeError):
        return "", []
    rows = [("Results", str(len(results)))]
    for key in WORST_HIGHEST + WORST_LOWEST:
        found = [(figures[key], name) for name, figures in results
                 if _is_number(figures.get(key))]
        if found:
            value, name = (max if key in WORST_HIGHEST else min)(found, key=lambda f: f[0])
            rows.append((_label(key), f"{figure_text(value)} ({name})"))
    keys = dict.fromkeys(key for _, figures in results for key in figures)
    for key in keys:
        values = [figures.get(key) for _, figures in results]
        if key in WORST_HIGHEST + WORST_LOWEST or _is_notes(values[0]):
            continue
        if all(value == values[0] for value in values):
            rows += figure_rows({key: values[0]})[0]
    noted = sum(1 for _, figures in results if any(_is_notes(v) and v for v in figures.values()))
    if noted:
        rows.append(("Results with notes", str(noted)))
    return operator, rows


def _is_notes(value):
    return isinstance(value, list) and all(isinstance(item, str) for item in value)


def _label(key):
    return FIGURE_LABELS.get(key, key.replace("_", " ").capitalize())


def result_rows(text):
    """(operator label, [(result name, [(label, value text)], [notes])]) of a last result kept
    by keep_result; ("", []) for an empty or unreadable one."""
    try:
        kept = json.loads(text)
        operator, results = str(kept["operator"]), list(kept["results"])
        rows = [(str(result["name"]), *figure_rows(result["figures"])) for result in results]
    except (ValueError, TypeError, KeyError, AttributeError):
        return "", []
    return operator, rows


def figure_rows(figures):
    """([(label, value text)], [notes]) of one result's figures: numbers to 4 digits, lists of
    numbers joined, lists of texts as notes."""
    rows, notes = [], []
    for key, value in figures.items():
        if _is_notes(value):
            notes += value
            continue
        label = _label(key)
        rows.append((label, ", ".join(map(figure_text, value)) if isinstance(value, list)
                     else figure_text(value)))
    return rows, notes


def figure_text(value):
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
