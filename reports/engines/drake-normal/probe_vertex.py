"""Drake's finger-wall contact normal around the Figure 5 triangle's vertices and along its edges.

The finger (radius r = 1 cm) is placed at depth 3 um: along each edge (51 points, true normal
the edge's) and around each vertex (39 directions strictly between the two edge normals,
true normal from the vertex to the finger centre). Prints the worst and median error (deg)
of Drake's penetration normal in each region.

Run: .venv/bin/python reports/engines/drake-normal/probe_vertex.py [cylinder-convex|sphere-boxes]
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
from pushpose.engines.drake.walls import polygon_boxes, vertex_posts

V = np.array([[0.0, 0.0], [0.12, 0.0], [0.04, 0.09]])
V = V - V.mean(0)
R, DEPTH = 0.01, 3e-6


def main(kind: str) -> None:
    sg = SceneGraph()
    src = sg.RegisterSource("probe")
    fo, ff = sg.RegisterFrame(src, GeometryFrame("o")), sg.RegisterFrame(src, GeometryFrame("f"))

    def add(frame, X, shape, name):
        sg.AssignRole(
            src, sg.RegisterGeometry(src, frame, GeometryInstance(X, shape, name)), ProximityProperties()
        )

    if kind == "cylinder-convex":
        add(
            fo,
            RigidTransform(),
            Convex(str(prism_obj(Path(tempfile.mkdtemp()) / "w.obj", V, -0.005, 0.005))),
            "w",
        )
        add(ff, RigidTransform(), Cylinder(R, 0.02), "finger")
    else:
        for k, (c, heading, size) in enumerate(polygon_boxes(V, 0.005, 2e-5)):
            add(fo, RigidTransform(RotationMatrix.MakeZRotation(heading), c), Box(*size), f"w{k}")
        for k, c in enumerate(vertex_posts(V, 1e-6)):
            add(fo, RigidTransform([c[0], c[1], 0.0]), Cylinder(1e-6, 0.01), f"p{k}")
        add(ff, RigidTransform(), Sphere(R), "finger")
    ctx = sg.CreateDefaultContext()

    def error(c: np.ndarray, n: np.ndarray) -> float:
        poses = FramePoseVector()
        poses.set_value(fo, RigidTransform())
        poses.set_value(ff, RigidTransform([c[0], c[1], 0.0]))
        sg.get_source_pose_port(src).FixValue(ctx, poses)
        q = sg.get_query_output_port().Eval(ctx)
        pairs = q.ComputePointPairPenetration()
        if not pairs:
            return math.nan
        f = np.zeros(2)  # depth-weighted normal from the walls to the finger (Drake's force direction)
        for pr in pairs:
            nh = np.asarray(pr.nhat_BA_W)[:2]
            f += pr.depth * (-nh if q.inspector().GetName(pr.id_B) == "finger" else nh)
        return abs(math.degrees(math.atan2(n[0] * f[1] - n[1] * f[0], n @ f)))

    faces, verts = [], []
    for k in range(3):
        a, b, c2 = V[k - 1], V[k], V[(k + 1) % 3]
        e1, e2 = b - a, c2 - b
        n1 = np.array([e1[1], -e1[0]]) / np.linalg.norm(e1)
        n2 = np.array([e2[1], -e2[0]]) / np.linalg.norm(e2)
        faces += [error(a + s * e1 + (R - DEPTH) * n1, n1) for s in np.linspace(0.0, 1.0, 51)]
        p1, p2 = math.atan2(n1[1], n1[0]), math.atan2(n2[1], n2[0])
        p2 += 2 * math.pi if p2 < p1 else 0.0
        for ph in np.linspace(p1, p2, 41)[1:-1]:
            n = np.array([math.cos(ph), math.sin(ph)])
            verts.append(error(b + (R - DEPTH) * n, n))
    f, v = np.array(faces), np.array(verts)
    print(
        f"{kind}: edges worst {np.nanmax(f):.3f} median {np.nanmedian(f):.4f} deg "
        f"({np.isnan(f).sum()} no contact); "
        f"vertex regions worst {np.nanmax(v):.3f} median {np.nanmedian(v):.4f} deg, "
        f"{int((v > 1).sum())} of {len(v)} above 1 deg ({np.isnan(v).sum()} no contact)"
    )


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "cylinder-convex")
