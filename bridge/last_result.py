"""The scene's last result: what an operator made, kept as JSON in
scene.offset_inspector.last_result by the operators (keep_result) and read back as rows by
the panel (result_rows)."""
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
    lines = []
    for name, figures, notes in result_rows(context.scene.offset_inspector.last_result)[1]:
        text = ", ".join(f"{label} {value}" for label, value in figures)
        lines.append(f"{name}: {text}" + (f" ({'; '.join(notes)})" if notes else ""))
    operator.report({'INFO'}, f"{operator.bl_label}: {'; '.join(lines)}")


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
        if isinstance(value, list) and all(isinstance(item, str) for item in value):
            notes += value
            continue
        label = FIGURE_LABELS.get(key, key.replace("_", " ").capitalize())
        rows.append((label, ", ".join(map(figure_text, value)) if isinstance(value, list)
                     else figure_text(value)))
    return rows, notes


def figure_text(value):
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)
