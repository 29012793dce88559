"""Write the MJCF props of the dual-arm replicas (``h2r_envs/assets/bimanual/``) from their dimensions.

Round walls are polygons of box segments on a circle (segment *i* at angle 2*pi*i/n, half-length
(r + t) * tan(pi/n) + 1 mm so that neighbours overlap), the way the UR5 replicas' bowl is made.
Rerun after changing a dimension: ``python scripts/make_bimanual_assets.py``; the files are committed.
"""

from __future__ import annotations

import math
from pathlib import Path

OUT = Path(__file__).resolve().parents[1] / "h2r_envs" / "assets" / "bimanual"
SITES = """      <site name="bottom_site" pos="0 0 {bottom:g}" rgba="0 0 0 0" size="0.005"/>
      <site name="top_site" pos="0 0 {top:g}" rgba="0 0 0 0" size="0.005"/>
      <site name="horizontal_radius_site" pos="{radius:g} 0 0" rgba="0 0 0 0" size="0.005"/>"""


def _doc(model: str, comment: str, rgba: str, geoms: list[str], bottom: float, top: float, radius: float) -> str:
    geoms = [g.replace(' group="0"', "").replace("/>", f' material="{model}" group="0"/>') for g in geoms]
    body = "\n".join(f"        {g}" for g in geoms)
    return f"""<?xml version="1.0" encoding="utf-8"?>
<!-- h2r dual-arm replicas: {comment}
     Written by scripts/make_bimanual_assets.py; object frame at the centre of the footprint on the table. -->
<mujoco model="{model}">
  <asset>
    <material name="{model}" rgba="{rgba}" specular="0.3" shininess="0.3"/>
  </asset>
  <worldbody>
    <body>
      <body name="object">
{body}
      </body>
{SITES.format(bottom=bottom, top=top, radius=radius)}
    </body>
  </worldbody>
</mujoco>
"""


def ring(radius: float, thickness: float, height: float, n: int, z0: float, extra: str = "") -> list[str]:
    """``n`` wall boxes of a round wall, inner radius ``radius``, from ``z0`` up ``height``."""
    half_len = (radius + thickness) * math.tan(math.pi / n) + 0.001
    out = []
    for i in range(n):
        a = 2 * math.pi * i / n
        r = radius + thickness / 2
        out.append(f'<geom name="wall{i:02d}" type="box" size="{thickness / 2:g} {half_len:.4f} {height / 2:g}" '
                   f'pos="{r * math.cos(a):.4f} {r * math.sin(a):.4f} {z0 + height / 2:g}" '
                   f'quat="{math.cos(a / 2):.6f} 0 0 {math.sin(a / 2):.6f}"{extra} group="0"/>')
    return out


def _round_base(inner: float, thickness: float, extra: str) -> list[str]:
    """The floor inside a round wall: two squares turned 45 degrees to each other, their corners within the
    wall. (A thin cylinder resting on the table sinks a few millimetres into it in MuJoCo's convex
    collision; boxes and the wall standing on the table do not.)"""
    half = inner / math.sqrt(2) + 0.002
    turns = ("1 0 0 0", f"{math.cos(math.pi / 8):.6f} 0 0 {math.sin(math.pi / 8):.6f}")
    return [f'<geom name="base{i}" type="box" size="{half:.4f} {half:.4f} {thickness / 2:g}" '
            f'pos="0 0 {thickness / 2:g}" quat="{q}"{extra}/>' for i, q in enumerate(turns)]


def bowl(name: str, rgba: str, inner: float, height: float, wall: float = 0.006) -> str:
    """A round bowl: a flat base disc and a wall of 16 boxes."""
    geoms = [*_round_base(inner, 0.006, ' density="500"'),
             *ring(inner, wall, height, 16, 0.0, ' density="500" friction="1.2 0.01 0.0001"')]
    return _doc(name, f"a bowl, inner radius {inner:g} m, wall {wall:g} m, rim {height:g} m above the table. "
                f"A free body (robosuite adds the joint).", rgba, geoms, 0.0, height, inner + wall)


def open_box(name: str, rgba: str, outer: tuple[float, float], height: float, wall: float = 0.006) -> str:
    """An open-topped box: a bottom and four walls; fixed in place (no joint)."""
    x, y = outer[0] / 2, outer[1] / 2
    h = height / 2
    geoms = [f'<geom name="bottom" type="box" size="{x:g} {y:g} {wall / 2:g}" pos="0 0 {wall / 2:g}"/>',
             f'<geom name="wall_front" type="box" size="{wall / 2:g} {y:g} {h:g}" pos="{-x + wall / 2:g} 0 {h:g}"/>',
             f'<geom name="wall_back" type="box" size="{wall / 2:g} {y:g} {h:g}" pos="{x - wall / 2:g} 0 {h:g}"/>',
             f'<geom name="wall_left" type="box" size="{x:g} {wall / 2:g} {h:g}" pos="0 {y - wall / 2:g} {h:g}"/>',
             f'<geom name="wall_right" type="box" size="{x:g} {wall / 2:g} {h:g}" pos="0 {-y + wall / 2:g} {h:g}"/>']
    return _doc(name, f"an open box, outside {outer[0]:g} x {outer[1]:g} x {height:g} m, walls {wall:g} m. "
                "Fixed in place (no joint); the env sets its pose per reset.", rgba, geoms, 0.0, height, x)


def _box(name: str, half: tuple[float, float, float], pos: tuple[float, float, float], extra: str = "") -> str:
    return (f'<geom name="{name}" type="box" size="{half[0]:g} {half[1]:g} {half[2]:g}" '
            f'pos="{pos[0]:g} {pos[1]:g} {pos[2]:g}"{extra}/>')


def cup(name: str, rgba: str, inner: float, height: float, wall: float = 0.005) -> str:
    """A wide cup (free body): a base disc and 16 wall boxes."""
    geoms = [*_round_base(inner, 0.008, ' density="400"'),
             *ring(inner, wall, height, 16, 0.0, ' density="400" friction="1.2 0.01 0.0001"')]
    return _doc(name, f"a cup, inner radius {inner:g} m, wall {wall:g} m, rim {height:g} m above the table. "
                "A free body.", rgba, geoms, 0.0, height, inner + wall)


def bottle(name: str, rgba: str, inner: float, height: float, wall: float = 0.005) -> str:
    """A square sauce bottle open at the top, with a tab above its -y wall to hold it by (thin along y,
    so that a down-pointing gripper whose fingers close along y pinches it). Free body."""
    o = inner / 2 + wall
    h = height / 2
    f = ' density="600" friction="1.2 0.01 0.0001"'
    geoms = [_box("bottom", (o, o, wall / 2), (0, 0, wall / 2), f),
             _box("wall_px", (wall / 2, o, h), (o - wall / 2, 0, h), f),
             _box("wall_nx", (wall / 2, o, h), (-o + wall / 2, 0, h), f),
             _box("wall_py", (o, wall / 2, h), (0, o - wall / 2, h), f),
             _box("wall_ny", (o, wall / 2, h), (0, -o + wall / 2, h), f),
             _box("tab", (0.016, 0.004, 0.02), (0, -o + 0.004, height + 0.018), f)]
    return _doc(name, f"a square sauce bottle, inside {inner:g} m across and {height:g} m tall, open at the top, "
                "a tab 2 cm above its -y wall to hold it by. A free body.", rgba, geoms, 0.0, height + 0.038, o)


def scale(name: str) -> str:
    """A kitchen scale (fixture): a base and a platform whose top carries the ``pad`` site, which the env's
    touch sensor reads."""
    geoms = [_box("base", (0.07, 0.07, 0.014), (0, 0, 0.014)),
             _box("platform", (0.06, 0.06, 0.003), (0, 0, 0.031), ' friction="1.2 0.01 0.0001"')]
    text = _doc(name, "a kitchen scale, 0.14 m square, platform top 0.034 m above the table; the env's touch "
                "sensor reads the normal force on the `pad` site. Fixed in place.", "0.25 0.25 0.28 1", geoms,
                0.0, 0.034, 0.07)
    pad = '        <site name="pad" type="box" size="0.06 0.06 0.006" pos="0 0 0.034" rgba="0 0 0 0"/>\n'
    return text.replace("      </body>\n", pad + "      </body>\n", 1)  # on the platform's body


def dustpan(name: str, rgba: str) -> str:
    """A dustpan (free body): a floor plate 1 mm thick (rubbish rolls onto it over the edge of its open
    +y side), side and back walls, and a handle tab on the back wall (thin along x: held with the fingers
    closing along x, the hand's narrow side faces the other arm)."""
    f = ' density="500" friction="0.6 0.01 0.0001"'
    geoms = [_box("floor", (0.06, 0.05, 0.0005), (0, 0, 0.0005), ' density="3000" friction="0.6 0.01 0.0001"'),
             _box("wall_back", (0.06, 0.003, 0.02), (0, -0.053, 0.02), f),
             _box("wall_px", (0.003, 0.05, 0.012), (0.063, 0, 0.012), f),
             _box("wall_nx", (0.003, 0.05, 0.012), (-0.063, 0, 0.012), f),
             _box("handle", (0.004, 0.016, 0.03), (0, -0.053, 0.07), f)]
    return _doc(name, "a dustpan: a 0.12 x 0.10 m floor 1 mm thick, walls at the back and sides, open at +y, a "
                "handle tab on the back wall. A free body.", rgba, geoms, 0.0, 0.1, 0.066)


def brush(name: str, rgba: str) -> str:
    """A hand brush (free body): a head 0.14 m wide along x (wider than the dustpan's mouth) and a handle
    tab above it (thin along x)."""
    f = ' density="300" friction="0.8 0.01 0.0001"'
    geoms = [_box("head", (0.07, 0.012, 0.012), (0, 0, 0.012), f),
             _box("handle", (0.004, 0.016, 0.04), (0, 0, 0.064), f)]
    return _doc(name, "a hand brush: a head 0.14 x 0.024 x 0.024 m, a handle tab 8 cm tall on it. A free body.",
                rgba, geoms, 0.0, 0.104, 0.07)


def main() -> None:
    OUT.mkdir(parents=True, exist_ok=True)
    files = {
        "blue_bowl.xml": bowl("h2r_blue_bowl", "0.15 0.3 0.85 1", inner=0.062, height=0.05),
        "green_bowl.xml": bowl("h2r_green_bowl", "0.2 0.7 0.25 1", inner=0.042, height=0.04),
        "pink_box.xml": open_box("h2r_pink_box", "0.95 0.55 0.7 1", (0.16, 0.22), 0.07),
        "blue_box.xml": open_box("h2r_blue_box", "0.2 0.35 0.9 1", (0.16, 0.22), 0.07),
        "cup.xml": cup("h2r_cup", "0.9 0.9 0.85 1", inner=0.04, height=0.07),
        "bottle.xml": bottle("h2r_bottle", "0.75 0.15 0.1 1", inner=0.05, height=0.09),
        "scale.xml": scale("h2r_scale"),
        "dustpan.xml": dustpan("h2r_dustpan", "0.2 0.45 0.8 1"),
        "brush.xml": brush("h2r_brush", "0.55 0.35 0.2 1"),
    }
    for name, text in files.items():
        (OUT / name).write_text(text)
        print(OUT / name)


if __name__ == "__main__":
    main()
