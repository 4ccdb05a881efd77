"""Reading a Rerun recording (.rrd) back: its scalar series and the views of its default blueprint."""

import numpy as np
import pyarrow.compute as pc
from rerun.chunk import RrdReader


def read_series(path):
    """entity path -> (index values, (rows, n) scalars), from the .rrd file."""
    out = {}
    for chunk in RrdReader(path).stream():
        rb = chunk.to_record_batch()
        if "Scalars:scalars" not in rb.schema.names:
            continue
        index = "time" if "time" in rb.schema.names else "trial"
        idx = rb.column(index)
        values = np.array(rb.column("Scalars:scalars").to_pylist())
        ent = chunk.entity_path.lstrip("/")
        if index == "time":
            idx = pc.cast(idx, "int64").to_numpy() * 1e-9
        else:
            idx = idx.to_numpy()
        prev = out.get(ent)
        out[ent] = (idx, values) if prev is None else (np.concatenate([prev[0], idx]), np.vstack([prev[1], values]))
    return out


def blueprint_views(path):
    """(view class, origin, contents queries) of every view of the file's default blueprint."""
    reader = RrdReader(path)
    assert len(reader.blueprints()) == 1
    views = {}
    for chunk in reader.stream(store=reader.blueprints()[0]):
        rb = chunk.to_record_batch()
        ent = chunk.entity_path
        for name in ("ViewBlueprint:class_identifier", "ViewBlueprint:space_origin", "ViewContents:query"):
            if name in rb.schema.names:
                views.setdefault(ent.split("/")[-1] if "ViewContents" in name else ent, {})[name] = \
                    [v for row in rb.column(name).to_pylist() if row for v in row]
    return views
