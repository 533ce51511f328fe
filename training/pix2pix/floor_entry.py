#!/usr/bin/env python3
"""Serve chalk_shadow from the chalk generator plus the computed floor shadow.

chalk_shadow is chalk on a floor that only catches shadows, so its molecule
is chalk's pixel for pixel and its floor depends on the scene's geometry
alone: the service computes the floor (src/floor.rs, with the teacher's
studio rig src/studio.json) and adds it to the chalk render. This writes the
manifest entry that says so: `chalk_shadow-<size>` as a copy of
`chalk-<size>` (the same graph, weights and golden files) with style
chalk_shadow and `floor_shadow: true`. Its quality is emptied; measure it as
the service serves it (evaluate.py adds the floor through `prot2prot floor`):

    training/pix2pix/.venv/bin/python training/pix2pix/floor_entry.py --manifest models/manifest.json
    training/pix2pix/.venv/bin/python training/pix2pix/evaluate.py --manifest models/manifest.json \\
        --id chalk_shadow-512 --write-quality      # and the other sizes, as export_style.sh does

export_style.sh re-derives the entry whenever it exports the chalk
generator it names.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
from pathlib import Path

from export import DESCRIPTIONS, DISPLAY_NAMES, MANIFEST_FORMAT, unreferenced


def derive(manifest: dict, source_id: str, new_id: str) -> dict:
    """The entry `new_id`: `source_id`'s generator with the floor shadow, as chalk_shadow."""
    entries = {m.get("id"): m for m in manifest.get("models", [])}
    src = entries.get(source_id)
    if src is None:
        raise SystemExit(f"error: no entry {source_id!r} in the manifest (have: {', '.join(map(str, entries))})")
    if src.get("style") != "chalk":
        raise SystemExit(f"error: {source_id!r} serves style {src.get('style')!r}; the floor goes on chalk's render")
    entry = copy.deepcopy(src)
    entry.update(id=new_id, style="chalk_shadow", display_name=DISPLAY_NAMES["chalk_shadow"],
                 description=DESCRIPTIONS["chalk_shadow"], floor_shadow=True, quality={})
    entry["provenance"] = {"floor_of": source_id,
                           "floor": "src/floor.rs: the teacher's studio floor (src/studio.json) computed from the "
                                    "scene and added to the generator's render",
                           "generator": src.get("provenance", {})}
    return entry


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--manifest", type=Path, required=True)
    ap.add_argument("--from", dest="source", default="chalk-512", help="the chalk generator's entry")
    ap.add_argument("--id", default=None, help="default: chalk_shadow-<size of --from>")
    args = ap.parse_args(argv)
    manifest = json.loads(args.manifest.read_text())
    if manifest.get("format") != MANIFEST_FORMAT or manifest.get("version") != 1:
        print(f"error: {args.manifest}: not a {MANIFEST_FORMAT} version 1 manifest", file=sys.stderr)
        return 1
    new_id = args.id or "chalk_shadow-" + args.source.rsplit("-", 1)[-1]
    entry = derive(manifest, args.source, new_id)
    models = manifest["models"]
    # The new entry replaces the one of that id, and any other chalk_shadow entry: one model serves a style.
    kept = [m for m in models if m.get("id") != new_id and m.get("style") != "chalk_shadow"]
    gone = [m["id"] for m in models if m not in kept]
    manifest["models"] = kept + [entry]
    tmp = args.manifest.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(manifest, indent=2) + "\n")
    tmp.replace(args.manifest)
    print(f"wrote {new_id!r}: {args.source}'s generator with the floor shadow"
          + (f" (replacing {', '.join(gone)})" if gone else "") + f" in {args.manifest}")
    stale = unreferenced(args.manifest.parent, manifest)
    if stale:
        print(f"note: no manifest entry uses {', '.join(stale)} any more; remove them (git rm)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
