#!/usr/bin/env python3
"""Writes the broken building files of tests/config/bad/ from good/base.json.

Each case is one mistake an admin makes; manifest.json says which JSON path the loader must name
and a fragment of its message, and whether it is an error or a warning. Run it after changing a
case; the generated files are committed so that `camnav check` can be run on any of them.
"""
import copy, json, os, sys

HERE = os.path.dirname(os.path.abspath(__file__))
BASE = json.load(open(os.path.join(HERE, "good", "base.json")))

def case(name, path, contains, kind="error", edit=None, raw=None, schema_valid=False):
    return dict(name=name, path=path, contains=contains, kind=kind, edit=edit, raw=raw,
                schema_valid=schema_valid)

def setp(doc, pointer, value):
    parts = pointer.strip("/").split("/")
    node = doc
    for p in parts[:-1]:
        node = node[int(p)] if isinstance(node, list) else node[p]
    last = parts[-1]
    if isinstance(node, list):
        node[int(last)] = value
    else:
        node[last] = value

def delp(doc, pointer):
    parts = pointer.strip("/").split("/")
    node = doc
    for p in parts[:-1]:
        node = node[int(p)] if isinstance(node, list) else node[p]
    if isinstance(node, list):
        del node[int(parts[-1])]
    else:
        del node[parts[-1]]

def s(pointer, value):
    return lambda d: setp(d, pointer, value)

def rm(pointer):
    return lambda d: delp(d, pointer)

def both(*edits):
    def f(d):
        for e in edits:
            e(d)
    return f

def add_landmark(lm):
    return lambda d: d["landmarks"].append(lm)

CASES = [
    case("bad-json-trailing-comma", "", "not valid JSON at line", raw='{"format": "camnav.building/1",}'),
    case("bad-json-truncated", "", "not valid JSON", raw=json.dumps(BASE)[:200]),
    case("bad-json-not-object", "", "must be an object", raw="[1, 2, 3]"),
    case("wrong-format", "/format", "must be \"camnav.building/1\"", edit=s("/format", "camnav.building/2")),
    case("missing-format", "/format", "is required", edit=rm("/format")),
    case("bad-building-id", "/id", "must match", edit=s("/id", "Has Spaces")),
    case("missing-name", "/name", "is required", edit=rm("/name")),
    case("no-floors", "/floors", "non-empty array", edit=s("/floors", [])),
    case("floor-elevation-string", "/floors/0/elevation_m", "must be a number", edit=s("/floors/0/elevation_m", "0")),
    case("duplicate-floor-id", "/floors/1/id", "duplicate floor id", edit=s("/floors/1/id", "L1"), schema_valid=True),
    case("floor-image-negative-scale", "/floors/0/image/px_per_m", "must be > 0",
         edit=s("/floors/0/image", {"path": "plan.png", "px_per_m": -5, "origin_px": [0, 0]})),
    case("wall-unknown-floor", "/walls/0/floor", "unknown floor \"L9\"", edit=s("/walls/0/floor", "L9"), schema_valid=True),
    case("area-self-intersecting", "/areas/0/polygon", "must be a simple polygon: edges",
         edit=s("/areas/0/polygon", [[0, 0], [10, 14], [10, 0], [0, 14]]), schema_valid=True),
    case("area-two-points", "/areas/0/polygon", "at least 3 points", edit=s("/areas/0/polygon", [[0, 0], [1, 1]])),
    case("area-zero-area", "/areas/1/polygon", "must be a simple polygon",
         edit=s("/areas/1/polygon", [[0, 0], [5, 0], [10, 0]]), schema_valid=True),
    case("landmark-missing-position", "/landmarks/1/position", "is required", edit=rm("/landmarks/1/position")),
    case("landmark-position-three-numbers", "/landmarks/0/position", "array of 2 numbers",
         edit=s("/landmarks/0/position", [1, 1, 0])),
    case("landmark-unknown-area", "/landmarks/0/area", "unknown area \"atrium\"",
         edit=s("/landmarks/0/area", "atrium"), schema_valid=True),
    case("landmark-area-other-floor", "/landmarks/4/area", "is on floor \"L1\"",
         edit=s("/landmarks/4/area", "hall"), schema_valid=True),
    case("duplicate-landmark-id", "/landmarks/1/id", "duplicate landmark id",
         edit=s("/landmarks/1/id", "door"), schema_valid=True),
    case("link-dangling-to", "/links/0/to", "unknown landmark \"kitchen\"", edit=s("/links/0/to", "kitchen"), schema_valid=True),
    case("link-self-loop", "/links/0/to", "two different landmarks", edit=s("/links/0/to", "door"), schema_valid=True),
    case("link-between-floors-without-length", "/links/2/length_m", "required for a link between floors",
         edit=rm("/links/2/length_m"), schema_valid=True),
    case("link-negative-length", "/links/1/length_m", "must be > 0", edit=s("/links/1/length_m", -2)),
    case("link-accessible-string", "/links/2/accessible", "must be true or false", edit=s("/links/2/accessible", "no")),
    case("disconnected-graph", "/links", "not connected: 2 parts", kind="warning",
         edit=add_landmark({"id": "island", "floor": "L2", "position": [2, 12]}), schema_valid=True),
    case("camera-fx-negative", "/cameras/0/intrinsics/fx", "must be > 0", edit=s("/cameras/0/intrinsics/fx", -900)),
    case("camera-width-fraction", "/cameras/0/intrinsics/width", "must be an integer",
         edit=s("/cameras/0/intrinsics/width", 1280.5)),
    case("camera-cx-outside", "/cameras/0/intrinsics/cx", "must be <= width",
         edit=s("/cameras/0/intrinsics/cx", 4000), schema_valid=True),
    case("camera-missing-intrinsics", "/cameras/0/intrinsics", "is required", edit=rm("/cameras/0/intrinsics")),
    case("camera-bad-source-scheme", "/cameras/0/source", "must start with rtsp://",
         edit=s("/cameras/0/source", "http://10.0.0.5/stream")),
    case("camera-source-unset-env", "/cameras/0/source", "environment variable CAM_TOKEN is not set",
         edit=s("/cameras/0/source", "rtsp://{CAM_TOKEN}@127.0.0.1/hall"), schema_valid=True),
    case("camera-pitch-out-of-range", "/cameras/0/rotation/pitch_deg", "must be <= 90",
         edit=s("/cameras/0/rotation/pitch_deg", 120)),
    case("camera-not-a-rotation", "/cameras/0/cam_from_floor", "is not a rotation",
         edit=both(rm("/cameras/0/rotation"), s("/cameras/0/cam_from_floor", [1, 0, 0, 0, 1, 0, 0, 0, 2])),
         schema_valid=True),
    case("camera-rotation-and-matrix", "/cameras/0/cam_from_floor", "not both",
         edit=s("/cameras/0/cam_from_floor", [1, 0, 0, 0, 1, 0, 0, 0, 1])),
    case("duplicate-camera-id", "/cameras/1/id", "duplicate camera id",
         edit=lambda d: d["cameras"].append(copy.deepcopy(d["cameras"][0])), schema_valid=True),
    case("poi-view-unknown-camera", "/pois/0/views/cam-atrium", "unknown camera \"cam-atrium\"",
         edit=s("/pois/0/views", {"cam-atrium": [[1, 1], [20, 1], [20, 20]]}), schema_valid=True),
    case("poi-view-outside-image", "/pois/0/views/cam-hall/2", "lies outside camera \"cam-hall\"'s 1280x720 image",
         edit=s("/pois/0/views/cam-hall", [[385, 147], [514, 145], [1516, 797], [389, 203]]), schema_valid=True),
    case("poi-view-self-intersecting", "/pois/0/views/cam-hall", "must be a simple polygon",
         edit=s("/pois/0/views/cam-hall", [[385, 147], [516, 197], [514, 145], [389, 203]]), schema_valid=True),
    case("poi-missing-views", "/pois/0/views", "is required", edit=rm("/pois/0/views")),
    case("poi-unknown-landmark", "/pois/0/landmark", "unknown landmark \"lift\"", edit=s("/pois/0/landmark", "lift"), schema_valid=True),
    case("poi-plane-zero-normal", "/pois/0/plane/normal", "zero vector",
         edit=s("/pois/0/plane/normal", [0, 0, 0]), schema_valid=True),
    case("poi-plane-up-parallel", "/pois/0/plane/up", "parallel to normal",
         edit=s("/pois/0/plane/up", [0, -2, 0]), schema_valid=True),
    case("poi-behind-camera", "/pois/0/views/cam-hall", "behind camera \"cam-hall\"", kind="warning",
         edit=s("/pois/0/position", [0.4, -3.0, 2.0]), schema_valid=True),
    case("unknown-field", "/cameras/0/zoom", "unknown field", kind="warning",
         edit=s("/cameras/0/zoom", 2), schema_valid=True),
    case("number-overflow", "", "not valid JSON: number overflow", raw='{"format": "camnav.building/1", "id": 1e3080}'),
    case("deep-nesting", "", "nested deeper than", raw='{"format": ' + "[" * 200 + "]" * 200 + "}"),
]

def main():
    out_dir = os.path.join(HERE, "bad")
    os.makedirs(out_dir, exist_ok=True)
    for f in os.listdir(out_dir):
        if f.endswith(".json"):
            os.remove(os.path.join(out_dir, f))
    manifest = []
    for i, c in enumerate(CASES, 1):
        fname = "%02d-%s.json" % (i, c["name"])
        if c["raw"] is not None:
            text = c["raw"]
        else:
            doc = copy.deepcopy(BASE)
            c["edit"](doc)
            text = json.dumps(doc, indent=1)
        with open(os.path.join(out_dir, fname), "w") as f:
            f.write(text + "\n")
        manifest.append({"file": fname, "kind": c["kind"], "path": c["path"],
                         "contains": c["contains"], "schema_valid": c["schema_valid"]})
    with open(os.path.join(out_dir, "manifest.json"), "w") as f:
        json.dump(manifest, f, indent=1)
        f.write("\n")
    print("wrote %d cases to %s" % (len(CASES), out_dir), file=sys.stderr)

if __name__ == "__main__":
    main()
