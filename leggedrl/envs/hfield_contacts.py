"""Heightfield contacts without MuJoCo Warp's vertical "side" correction, which gives a foot at a step's face a
contact up to a step deep, up or down by the direction the face looks.

MJWarp collides a geom with each triangular prism of a heightfield by GJK/EPA. Where the feature it finds involves a
prism's side (the walls between neighbouring prisms are not part of the surface), it replaces the contact by a
vertical one: at the prism's top triangle where the geom's lowest point lies over that triangle, and otherwise at the
height of one of the triangle's corners, picked by the signs of the point's affine coordinates (MJWarp 4.0 and 4.2,
"TODO ... extreme prism heights" there). On flat ground every corner has the same height and that is harmless. On a
step the triangles that span the riser join corners a whole step apart: a foot sphere touching the riser gets a
contact at the step's top, 0.18 m deep, pushing it up, or one at the step's foot pulling it down, and which of the two
depends on how the riser lies against the cells' diagonal. Robots then climb stairs facing one way of the world far
better than the other (docs/results.md section 19: the ANYmal C policy of 2026-12-13 crosses 0.21 m steps walking -x,
not +x, whichever way its body faces).

With `env.physics.hfield_side_contacts=drop` (the default) the correction is off: every prism's contact is GJK/EPA's
own, as in MuJoCo's C collider, and mirrored risers push a mirrored foot alike. The patch rewrites the condition that
sends a contact to the correction, in the two functions' source as installed (`_epa_witness`, the deep case;
`_inflate`, the shallow one), before any kernel is built; where the source does not hold that condition (a newer
MJWarp changed it) it says so in the log and leaves the function as it is.
tests/envs/terrain/test_hfield_contacts.py checks mirrored risers against each other and against MuJoCo's contacts.
"""

from __future__ import annotations

import inspect
import linecache
import logging
import re
import textwrap
from collections.abc import Mapping
from typing import Any

import warp as wp

log = logging.getLogger(__name__)

# the condition that sends a heightfield prism's side contact to the vertical correction, per function
_CORRECTION = {
    "_epa_witness": re.compile(r"if geomtype1 == GeomType\.HFIELD and \(i1 != i2 or i1 != i3\):"),
    "_inflate": re.compile(r"if geomtype1 == GeomType\.HFIELD:"),
}
# a geom type no geom has: the branch is never taken
_NO_TYPE = "-1"
_installed = False  # the patch is in both of MJWarp's functions


def _patched_source(name: str, source: str) -> str | None:
    matches = list(_CORRECTION[name].finditer(source))
    if len(matches) != 1:
        log.warning(
            "mujoco_warp's collision_gjk.%s does not hold the heightfield side correction leggedrl turns off (found %d "
            "copies, expected 1): this MJWarp changed it and is used as it is; whether its contacts at step faces are "
            "right is what tests/envs/terrain/test_hfield_contacts.py checks",
            name,
            len(matches),
        )
        return None
    match = matches[0]
    return source[: match.start()] + match[0].replace("GeomType.HFIELD", _NO_TYPE) + source[match.end() :]


def _turn_off_the_side_correction() -> None:
    """Install the patch: once per process (`configure`), before the first MJWarp collision kernel is built."""
    global _installed
    from mujoco_warp._src import collision_gjk

    namespace = vars(collision_gjk)
    patched = 0
    for name in _CORRECTION:
        original = namespace[name]
        try:
            source = textwrap.dedent(inspect.getsource(original.func))
        except (OSError, TypeError) as err:  # installed without its sources
            log.warning("mujoco_warp's collision_gjk.%s has no source to patch (%s): used as it is", name, err)
            continue
        source = _patched_source(name, source.removeprefix("@wp.func\n"))
        if source is None:
            continue
        # compiled in the module's own namespace, so names resolve as in the original, and registered as the same
        # Warp function (same key and module): the callers' kernels are generated with this body
        filename = f"<leggedrl patch of {collision_gjk.__name__}.{name}>"
        # Warp reads a function's source through inspect, which finds this text in linecache (an entry without a
        # modification time stays there)
        linecache.cache[filename] = (len(source), None, source.splitlines(keepends=True), filename)
        code = compile(source, filename, "exec")
        scope: dict = {}
        exec(code, namespace, scope)
        namespace[name] = wp.func(scope[name])
        patched += 1
    _installed = patched == len(_CORRECTION)


def installed() -> bool:
    """Whether this process's MJWarp runs with the correction off."""
    return _installed


MODES = ("drop", "mjwarp")
_told_of_an_old_config = False  # said once per process
_mode: str | None = None  # what this process's first simulation chose


def hfield_side_contacts_of(physics: Mapping[str, Any]) -> str:
    """The mode an env's physics config asks for. A config composed since the key exists always holds it; one without
    it (a checkpoint's or an exported policy's from before 2026-12-25) was trained with MJWarp's contacts as they are,
    and keeps them, so that its policy runs in the physics it learnt in."""
    global _told_of_an_old_config
    mode = physics.get("hfield_side_contacts")
    if mode is None:
        if not _told_of_an_old_config:
            _told_of_an_old_config = True
            log.warning(
                "this config predates env.physics.hfield_side_contacts: its policy was trained with MJWarp's "
                "heightfield contacts as they are ('mjwarp'), which this env keeps; the default since is 'drop' "
                "(docs/results.md 19)"
            )
        return "mjwarp"
    return str(mode)


def configure(mode: str) -> str:
    """`env.physics.hfield_side_contacts` for this process: "drop" installs the patch, "mjwarp" leaves MJWarp as it
    is; returns the mode the process simulates with. A kernel generated with one cannot be regenerated with the other
    in the same process, so the first simulation's mode stays: a later one that asks for the other is told so in the
    log and runs with the first's (one command, one mode; a test session mixing policies of both kinds)."""
    global _mode
    if mode not in MODES:
        raise ValueError(f"env.physics.hfield_side_contacts={mode!r} is not one of {list(MODES)}")
    if _mode is not None and mode != _mode:
        log.warning(
            "env.physics.hfield_side_contacts=%r asked for, but this process already simulates with %r (MJWarp's "
            "kernels are generated once per process) and goes on so: run %r in a process of its own",
            mode,
            _mode,
            mode,
        )
        return _mode
    if _mode is None and mode == "drop":
        _turn_off_the_side_correction()
    _mode = mode
    return _mode
