"""A robot's alternative collision shapes: `robot.collision=<variant>` edits named geoms of its MJCF.

A robot YAML may list variants under `collision_variants`, each a mapping from geom name to an edit (new
`type`, `size`, `fromto`, `pos`, `quat`) or to null (the geom is removed). ANYmal C's `legged_gym` variant puts
back the reference's base, one capsule, in place of the MJCF's larger envelope of the real robot's shells, so
that the two can be compared (docs/robots.md 4.4). The same edits are applied wherever the MJCF is loaded:
training (scene.build_scene), the exported contract (`robot.collision_edits`) and sim2sim.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import mujoco

GEOM_TYPES = {
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "capsule": mujoco.mjtGeom.mjGEOM_CAPSULE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
    "box": mujoco.mjtGeom.mjGEOM_BOX,
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
}
EDITABLE = ("type", "size", "fromto", "pos", "quat")


def collision_edits(robot: Mapping[str, Any]) -> dict[str, dict[str, Any] | None]:
    """The geom edits of the variant `robot.collision` names ({} for none), checked against the robot's list."""
    chosen = robot.get("collision")
    if chosen is None:
        return {}
    variants = robot.get("collision_variants") or {}
    if chosen not in variants:
        raise ValueError(
            f"robot.collision={chosen!r} is not a collision variant of robot {robot.get('name')!r}; "
            f"accepted: {sorted(variants)} or null (the MJCF's shapes)"
        )
    return {str(name): (None if edit is None else dict(edit)) for name, edit in variants[chosen].items()}


def removed_geoms(edits: Mapping[str, Mapping[str, Any] | None]) -> set[str]:
    """The geoms the edits remove (those mapped to null)."""
    return {name for name, edit in edits.items() if edit is None}


def apply_geom_edits(spec: mujoco.MjSpec, edits: Mapping[str, Mapping[str, Any] | None]) -> set[str]:
    """Edit or remove the named geoms of `spec` in place; returns the names removed."""
    for name, edit in edits.items():
        geom = spec.geom(name)
        if geom is None:
            known = sorted(g.name for g in spec.geoms if g.name)
            raise ValueError(f"collision edit of geom {name!r}: the MJCF has no such geom; named geoms: {known}")
        if edit is None:
            spec.delete(geom)
            continue
        unknown = set(edit) - set(EDITABLE)
        if unknown:
            raise ValueError(
                f"collision edit of geom {name!r}: fields {sorted(unknown)} are not editable; {EDITABLE} are"
            )
        if "type" in edit:
            if edit["type"] not in GEOM_TYPES:
                raise ValueError(
                    f"collision edit of geom {name!r}: type {edit['type']!r}; accepted: {sorted(GEOM_TYPES)}"
                )
            geom.type = GEOM_TYPES[edit["type"]]
        if "size" in edit:
            geom.size = [*map(float, edit["size"]), 0.0, 0.0, 0.0][:3]
        for field in ("fromto", "pos", "quat"):
            if field in edit:
                setattr(geom, field, [float(v) for v in edit[field]])
    return removed_geoms(edits)


def kept(names: Iterable[str], removed: set[str]) -> list[str]:
    """The geoms of a sensor list (feet, penalized, termination) that a variant did not remove."""
    return [n for n in names if n not in removed]
