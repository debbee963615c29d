"""Offset results as the objects a user handles, in Blender and in the batch (no bpy here).

Every method's result entity is one object, except the exact method's
(core.methods.bastl.exact_offset):
the offset of one source surface is many pieces (rational triangular patches with trims, each
an exact offset of part of one triangle of the surface's quadratic spline), listed after the
spline's triangles themselves (meta role "approximation": what is offset, not an offset).
Those pieces become ONE offset object per source surface (its mesh tells them apart by
`oi_patch`, its stored data holds every piece with its own meta), and the triangles are
counted with it as its approximation, not as offsets.

`groups(results)` -> [Group]: name, entities (the offset entities of the object), triangles
(the approximation triangles they are exact offsets of), meta (the figures of the object:
the entity's own meta, or for the exact method's pieces the figures of them all, group_meta).
"""
from dataclasses import dataclass, field

from ..core.formats import exchange

PIECES, TRIANGLES = "offset_pieces", "approximation_triangles"  # the counts of a group's meta

# figures of an exact offset object: the largest over its pieces
LARGEST = ("certified_bound", "max_error", "max_error_to_offset", "max_error_from_offset",
           "spline_distance", "degree", "tolerance", "distance")


@dataclass
class Group:
    name: str
    entities: list
    triangles: list = field(default_factory=list)
    meta: dict = field(default_factory=dict)

    @property
    def exact(self):
        return self.meta.get(PIECES) is not None


def is_approximation(entity):
    return entity.meta.get("role") == "approximation"


def groups(results):
    """The objects of a method's results, in their order: the exact method's pieces one object
    per source surface ("<source>.offset"), with the approximation triangles of that source;
    any other result one object of its own (its name, its meta)."""
    out, exact = [], {}
    triangles = {}
    for entity in results:
        if is_approximation(entity):
            triangles.setdefault(tuple(exchange.source_names(entity)), []).append(entity)
        elif entity.meta.get("method") == "exact":
            key = tuple(exchange.source_names(entity))
            if key not in exact:
                exact[key] = Group(f"{'+'.join(key) or entity.name}.offset", [])
                out.append(exact[key])
            exact[key].entities.append(entity)
        else:
            out.append(Group(entity.name, [entity], meta=dict(entity.meta)))
    for key, group in exact.items():
        group.triangles = triangles.get(key, [])
        group.meta = group_meta(group.entities, group.triangles)
    return out


def group_meta(pieces, triangles=()):
    """The figures of one exact offset object: method, source, error_measure of its pieces;
    the largest of their LARGEST figures; seconds summed; flags summarised (flag_summary);
    offset_pieces and approximation_triangles counted, the spline's grid."""
    metas = [p.meta for p in pieces]
    meta = {"method": "exact", "source": exchange.source_names(pieces[0]),
            PIECES: len(pieces), TRIANGLES: len(triangles)}
    if triangles and "grid" in triangles[0].meta:
        meta["grid"] = "x".join(str(int(n)) for n in triangles[0].meta["grid"])
    measures = sorted({m["error_measure"] for m in metas if "error_measure" in m})
    if measures:
        meta["error_measure"] = " + ".join(measures)
    for key in LARGEST:
        values = [m[key] for m in metas if isinstance(m.get(key), (int, float))]
        if values:
            meta[key] = max(values)
    seconds = [m["seconds"] for m in metas if isinstance(m.get("seconds"), (int, float))]
    if seconds:
        meta["seconds"] = sum(seconds)
    flags = flag_summary(pieces)
    if flags:
        meta["flags"] = flags
    return meta


def flag_summary(pieces):
    """One flag per kind (the text before its first ':') among the pieces' flags: the text
    itself when every piece flagged says the same, else the one of the piece with the largest
    max_error; with how many of the pieces carry it."""
    kinds = {}
    for piece in pieces:
        for flag in piece.meta.get("flags", ()):
            kinds.setdefault(flag.split(":", 1)[0], []).append((piece, flag))
    out = []
    for flagged in kinds.values():
        piece, flag = max(flagged, key=lambda pf: float(pf[0].meta.get("max_error") or 0.0))
        count = len({id(p) for p, _ in flagged})
        out.append(flag if len(pieces) == 1 else f"{flag} ({count} of {len(pieces)} pieces)")
    return out
