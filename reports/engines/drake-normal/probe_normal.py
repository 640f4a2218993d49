"""Drake's reported finger-wall contact normal against the exact one, around an ellipse.

A disc finger (radius r) is placed outside the ellipse (semi-axes a, b) at the exact
normal offset r - depth from the boundary point at parameter t, so the true contact normal is
the ellipse's outward normal there. The penetration query of a bare SceneGraph gives Drake's
normal; the angle between them (deg) is printed per t, with the depth Drake reports.

Run: .venv/bin/python reports/engines/drake-normal/probe_normal.py [finger=cylinder|sphere]
       [walls=convex|boxes] [sides=512] [depth=3e-6]
"""

from __future__ import annotations

import math
import sys
import tempfile
from pathlib import Path

import numpy as np
from pydrake.geometry import (
    Box,
    Convex,
    Cylinder,
    FramePoseVector,
    GeometryFrame,
    GeometryInstance,
    ProximityProperties,
    SceneGraph,
    Sphere,
)
from pydrake.math import RigidTransform, RotationMatrix

from pushpose.engines.drake.meshes import prism_obj

A, B, R = 0.05, 0.03, 0.01


def main(argv: list[str]) -> None:
    opt = dict(a.split("=") for a in argv)
    finger = opt.get("finger", "cylinder")
    walls = opt.get("walls", "convex")
    sides = int(opt.get("sides", 512))
    depth = float(opt.get("depth", 3e-6))
    tmp = Path(tempfile.mkdtemp())
    sg = SceneGraph()
    src = sg.RegisterSource("probe")
    f_obj = sg.RegisterFrame(src, GeometryFrame("obj"))
    f_fin = sg.RegisterFrame(src, GeometryFrame("fin"))
    if walls == "convex":
        t = np.linspace(0.0, 2 * math.pi, sides, endpoint=False)
        outline = np.stack([A * np.cos(t), B * np.sin(t)], axis=1)
        g = sg.RegisterGeometry(
            src,
            f_obj,
            GeometryInstance(
                RigidTransform(), Convex(str(prism_obj(tmp / "w.obj", outline, -0.005, 0.005))), "walls"
            ),
        )
        sg.AssignRole(src, g, ProximityProperties())
    else:  # boxes tangent to the ellipse at equally spaced normal angles (circumscribed polygon)
        from pushpose.engines.drake.walls import ellipse_boxes

        for k, (centre, heading, size) in enumerate(ellipse_boxes(A, B, sides, 0.005, 0.004)):
            X = RigidTransform(RotationMatrix.MakeZRotation(heading), centre)
            g = sg.RegisterGeometry(src, f_obj, GeometryInstance(X, Box(*size), f"w{k}"))
            sg.AssignRole(src, g, ProximityProperties())
    shape = Cylinder(R, 0.02) if finger == "cylinder" else Sphere(R)
    g = sg.RegisterGeometry(src, f_fin, GeometryInstance(RigidTransform(), shape, "finger"))
    sg.AssignRole(src, g, ProximityProperties())
    ctx = sg.CreateDefaultContext()
    worst = worst_force = 0.0
    for t in np.linspace(0.0, math.pi / 2, 19):
        p = np.array([A * math.cos(t), B * math.sin(t)])
        n = np.array([B * math.cos(t), A * math.sin(t)])
        n /= np.linalg.norm(n)
        c = p + (R - depth) * n
        poses = FramePoseVector()
        poses.set_value(f_obj, RigidTransform())
        poses.set_value(f_fin, RigidTransform([c[0], c[1], 0.0]))
        sg.get_source_pose_port(src).FixValue(ctx, poses)
        q = sg.get_query_output_port().Eval(ctx)
        pairs = q.ComputePointPairPenetration()
        if not pairs:
            print(f"t={math.degrees(t):5.1f} deg: no contact")
            continue
        angs = []
        f = np.zeros(2)  # the depth-weighted normal: the direction of Drake's summed force
        for pr in pairs:
            nh = np.asarray(pr.nhat_BA_W)[:2]
            # normal from the walls towards the finger
            if q.inspector().GetName(pr.id_B) == "finger":
                nh = -nh
            angs.append(math.degrees(math.atan2(n[0] * nh[1] - n[1] * nh[0], n @ nh)))
            f += pr.depth * nh
            d = pr.depth
        force_err = math.degrees(math.atan2(n[0] * f[1] - n[1] * f[0], n @ f))
        worst_force = max(worst_force, abs(force_err))
        radial = math.degrees(math.atan2(c[1], c[0]) - math.atan2(n[1], n[0]))
        worst = max(worst, max(abs(x) for x in angs))
        print(
            f"t={math.degrees(t):5.1f} deg: {len(pairs)} pair(s), "
            f"normal error {', '.join(f'{x:+.3f}' for x in angs)} deg, "
            f"force normal error {force_err:+.3f} deg, depth {d:.3g} m; radial-normal angle {radial:+.2f} deg"
        )
    print(
        f"worst |normal error| {worst:.3f} deg per pair, {worst_force:.3f} deg of the summed force "
        f"({finger} finger, {walls} walls, "
        f"{sides} sides, depth {depth:g} m)"
    )


if __name__ == "__main__":
    main(sys.argv[1:])
