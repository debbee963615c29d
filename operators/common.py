"""What several operators share: Object Mode only, the progress indicator, the last result."""
import json


class ObjectModeOnly:
    """Mixin: the operator runs in Object Mode only, and says so when it cannot run."""

    @classmethod
    def poll(cls, context):
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode")
            return False
        return True


class Progress:
    """The window manager's progress indicator around long work, as a context manager.

    `update(fraction, message=None)` is the callback the engine's long functions take.
    """

    def __init__(self, context):
        self.wm = context.window_manager

    def __enter__(self):
        self.wm.progress_begin(0, 1000)
        return self

    def update(self, fraction, message=None):
        self.wm.progress_update(int(1000 * min(max(fraction, 0.0), 1.0)))

    def __exit__(self, *exc):
        self.wm.progress_end()
        return False


# ---------------------------------------------------------------- the last result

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
