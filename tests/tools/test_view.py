"""The live viewer: its scene pieces on hand-made MuJoCo models, and the viser page driven by headless Chromium.

The browser test starts the viewer on a free loopback port (port=0) with a fresh (untrained) checkpoint, opens the
page in Debian's Chromium through playwright, and checks that the client connects, that commands set with
the page's sliders reach the env (the followed world's command buffer and the observation the policy acts
on), and that the world picker changes the world followed. An untrained policy does not track a command,
so no velocity is asserted. Without viser, playwright or a chromium binary the test is skipped.
"""

from __future__ import annotations

import os
import shutil
import sys
import threading
import time

import mujoco
import numpy as np
import pytest
from conftest import CONF
from fresh_checkpoint import write_fresh_checkpoint
from hydra import compose, initialize_config_dir

HFIELD_XML = """
<mujoco>
  <asset><hfield name="bump" nrow="3" ncol="4" size="1.5 1.0 0.4 0.1"
                 elevation="0 0 0 0  0 1 0.5 0  0 0 0 0"/></asset>
  <worldbody>
    <geom type="hfield" hfield="bump" pos="2 3 -0.2"/>
    <body name="base" pos="0 0 0.5">
      <freejoint/>
      <geom type="box" size="0.2 0.1 0.05"/>
      <geom type="capsule" size="0.02 0.1" pos="0.2 0 0"/>
      <geom type="sphere" size="0.03" group="4"/>
    </body>
  </worldbody>
</mujoco>
"""


def test_the_heightfield_mesh_holds_mujocos_surface_heights():
    from leggedrl.tools.viser_scene import heightfield_mesh

    model = mujoco.MjModel.from_xml_string(HFIELD_XML)
    vertices, faces = heightfield_mesh(model, 0)
    assert vertices.shape == (12, 3) and faces.shape == (2 * 2 * 3, 3)
    # MuJoCo stores the XML's top row last (rows run along +y); x spans [-1.5, 1.5] in 4 columns
    heights = vertices[:, 2].reshape(3, 4)
    np.testing.assert_allclose(heights[1], [0.0, 0.4, 0.2, 0.0], atol=1e-6)
    np.testing.assert_allclose(vertices[:4, 0], [-1.5, -0.5, 0.5, 1.5], atol=1e-6)
    np.testing.assert_allclose(vertices[::4, 1], [-1.0, 0.0, 1.0], atol=1e-6)
    # every triangle faces up (+z), so the surface is lit from above
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    assert np.all(np.cross(b - a, c - a)[:, 2] > 0)


def test_the_scene_draws_the_visible_robot_geoms_at_their_body_poses():
    pytest.importorskip("viser", reason="the viewer needs viser (pip install viser)")
    import viser

    from leggedrl.tools.viser_scene import ViserScene

    model = mujoco.MjModel.from_xml_string(HFIELD_XML)
    server = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)  # port 0: any free one
    try:
        scene = ViserScene(server, model, mujoco.MjData(model), base_body=1, terrain_radius=None)
        qpos = np.array([1.0, 2.0, 0.7, np.cos(0.3), 0.0, 0.0, np.sin(0.3)])  # yawed by 0.6 rad
        base = scene.show(qpos)
        np.testing.assert_allclose(base, [1.0, 2.0, 0.7])
        (frame,) = scene.bodies.values()  # one body; its hidden group-4 sphere is left out
        np.testing.assert_allclose(frame.position, [1.0, 2.0, 0.7])
        np.testing.assert_allclose(frame.wxyz, qpos[3:])
        drawn = [server.scene.get_handle_by_name(f"/robot/body1/geom{g}") is not None for g in (1, 2, 3)]
        assert drawn == [True, True, False]  # box, capsule; not the sphere in hidden group 4
        assert len(scene.chunk_handles) == 1  # the terrain was sent
    finally:
        server.stop()


def test_the_mujoco_window_without_a_display_is_refused_before_anything_is_built():
    from leggedrl.tools.view import require_display, view

    with pytest.raises(RuntimeError, match=r"no display \(DISPLAY and WAYLAND_DISPLAY are unset\).*viewer=viser"):
        require_display("linux", {})
    require_display("linux", {"DISPLAY": ":0"})
    require_display("linux", {"WAYLAND_DISPLAY": "wayland-0"})
    require_display("darwin", {})  # macOS and Windows windows need no X server
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        with pytest.raises(RuntimeError, match="viewer=mujoco opens a window"):  # a policy that does not exist:
            view(view_config("policy=no_such_policy", "viewer=mujoco"))  # refused before it is looked for


def view_config(*overrides: str):
    with initialize_config_dir(config_dir=CONF, version_base="1.3"):
        return compose("view", overrides=list(overrides))


def wait_for(condition, what: str, timeout_s: float = 120.0):
    """Poll `condition()` until it is truthy (returned) or fail naming `what`."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        value = condition()
        if value:
            return value
        time.sleep(0.1)
    raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")


def chromium_page(playwright):
    executable = shutil.which("chromium") or shutil.which("chromium-browser")
    if executable is None:
        pytest.skip("no chromium binary on PATH (Debian: apt-get install -y chromium)")
    # software WebGL: a CI machine has no GPU
    browser = playwright.chromium.launch(
        executable_path=executable, args=["--use-gl=angle", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"]
    )
    page = browser.new_page(viewport={"width": 800, "height": 600})  # software rendering: fewer pixels, less CPU
    page.set_default_timeout(120_000)  # [ms] a CI machine shared with other jobs can be slow to render
    return browser, page


def slider_thumb(page, label: str):
    """The thumb of the viser slider labelled `label` (the label points at the slider's root)."""
    target = page.locator("label", has_text=label).get_attribute("for")
    return page.locator(f'[id="{target}"] [role="slider"]')


@pytest.mark.slow
def test_the_page_steers_the_followed_robot(tmp_path):
    pytest.importorskip("viser", reason="the viewer needs viser (pip install viser)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="the browser test needs playwright")
    from leggedrl.tools.view import ViserViewer

    checkpoint = write_fresh_checkpoint(tmp_path, "terrain=flat")
    cfg = view_config(f"checkpoint={checkpoint}", "device=cpu", "num_envs=2", "port=0")  # any free port
    viewer = ViserViewer(cfg)
    loop = viewer.loop
    runner = threading.Thread(target=viewer.run, daemon=True)
    runner.start()
    try:
        with sync_api.sync_playwright() as playwright:
            browser, page = chromium_page(playwright)
            page.goto(viewer.url)
            wait_for(viewer.server.get_clients, "the page's websocket client to connect")
            page.get_by_text("iteration 0").wait_for()  # the GUI reached the page
            assert loop.commanded() == (0.0, 0.0, 0.0)

            slider_thumb(page, "vx [m/s]").press("End")  # the slider's maximum: the trained range's 1.0
            slider_thumb(page, "yaw rate [rad/s]").press("Home")  # its minimum, -1.0
            wait_for(lambda: loop.commanded() == (1.0, 0.0, -1.0), "the sliders' command in the env's buffer")
            steps = loop.steps
            wait_for(lambda: loop.steps > steps + 1, "two policy steps under the new command")
            np.testing.assert_allclose(loop.observed_command(), (1.0, 0.0, -1.0), atol=1e-6)

            page.get_by_role("button", name="stop (zero command)").click()
            wait_for(lambda: loop.commanded() == (0.0, 0.0, 0.0), "the stop button's zero command")

            page.get_by_label("world", exact=True).click()  # the world picker
            page.get_by_role("option", name="1", exact=True).click()
            wait_for(lambda: loop.world == 1, "the picker to follow world 1")
            steps = loop.steps
            wait_for(lambda: loop.steps > steps, "a policy step after the switch")
            page.screenshot(path=tmp_path / "viewer.png")
            print(f"page to look at: {tmp_path / 'viewer.png'}")
            browser.close()
    finally:
        viewer.close()
        runner.join(timeout=30)
    assert not runner.is_alive()
