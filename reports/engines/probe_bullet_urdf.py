"""Route (a) for lifting Bullet's 41-feet limit: build the feet multibody from a URDF.

Writes a URDF of the backend's feet construction (x, y slides and a z hinge, then per foot
a local x slide, y slide and z slide with a 1 mm sphere) with N feet, loads it with
``loadURDF`` and prints how many joints Bullet built, whether their types and order are
those written, and whether the joint-state API (getJointState on joint 0, the first slide)
and getLinkState still answer. Also the collision margin a URDF mesh gets and whether
``changeDynamics(collisionMargin=)`` changes it on a link.

Run: .venv/bin/python reports/engines/probe_bullet_urdf.py N [N ...]
"""

from __future__ import annotations

import os
import sys
import tempfile

from pushpose.engines.bullet._pybullet import pb

INERT = '<inertial><mass value="{m}"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial>'
SPHERE = '<collision><geometry><sphere radius="0.001"/></geometry></collision>'
MESH = '<collision><geometry><mesh filename="walls.obj"/></geometry></collision>'
LIMIT = '<limit lower="1" upper="-1" effort="0" velocity="0"/>'


def joint(name, typ, parent, child, xyz, axis):
    lim = LIMIT if typ == "prismatic" else ""
    return (
        f'<joint name="{name}" type="{typ}"><parent link="{parent}"/><child link="{child}"/>'
        f'<origin xyz="{xyz}"/><axis xyz="{axis}"/>{lim}</joint>'
    )


def urdf(n_feet: int) -> tuple[str, list[int]]:
    out = ['<robot name="o">', f'<link name="base">{INERT.format(m=0)}</link>']
    out += [
        f'<link name="px">{INERT.format(m=1e-6)}</link>',
        joint("jx", "prismatic", "base", "px", "0 0 0", "1 0 0"),
    ]
    out += [
        f'<link name="py">{INERT.format(m=1e-6)}</link>',
        joint("jy", "prismatic", "px", "py", "0 0 0", "0 1 0"),
    ]
    out += [
        f'<link name="obj">{INERT.format(m=0.1)}{MESH}</link>',
        joint("jt", "continuous", "py", "obj", "0 0 0.02", "0 0 1"),
    ]
    types = [pb.JOINT_PRISMATIC, pb.JOINT_PRISMATIC, pb.JOINT_REVOLUTE]
    for i in range(n_feet):
        x = f"{0.001 * i:.4f} 0 -0.019"
        out += [
            f'<link name="f{i}x">{INERT.format(m=1e-6)}</link>',
            joint(f"f{i}jx", "prismatic", "obj", f"f{i}x", x, "1 0 0"),
        ]
        out += [
            f'<link name="f{i}y">{INERT.format(m=1e-6)}</link>',
            joint(f"f{i}jy", "prismatic", f"f{i}x", f"f{i}y", "0 0 0", "0 1 0"),
        ]
        out += [
            f'<link name="f{i}">{INERT.format(m=1e-3)}{SPHERE}</link>',
            joint(f"f{i}jz", "prismatic", f"f{i}y", f"f{i}", "0 0 0", "0 0 1"),
        ]
        types += [pb.JOINT_PRISMATIC] * 3
    out.append("</robot>")
    return "\n".join(out), types


OBJ = """v -0.05 -0.05 -0.005
v 0.05 -0.05 -0.005
v 0.05 0.05 -0.005
v -0.05 0.05 -0.005
v -0.05 -0.05 0.005
v 0.05 -0.05 0.005
v 0.05 0.05 0.005
v -0.05 0.05 0.005
f 1 2 3
f 1 3 4
f 5 7 6
f 5 8 7
f 1 5 6
f 1 6 2
f 2 6 7
f 2 7 3
f 3 7 8
f 3 8 4
f 4 8 5
f 4 5 1
"""


def probe(n_feet: int) -> str:
    text, types = urdf(n_feet)
    with tempfile.TemporaryDirectory() as tmp:
        with open(os.path.join(tmp, "walls.obj"), "w") as fh:
            fh.write(OBJ)
        path = os.path.join(tmp, "o.urdf")
        with open(path, "w") as fh:
            fh.write(text)
        cid = pb.connect(pb.DIRECT)
        body = pb.loadURDF(path, useFixedBase=True, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
    n = pb.getNumJoints(body, physicsClientId=cid)
    infos = [pb.getJointInfo(body, j, physicsClientId=cid) for j in range(n)]
    in_order = n == len(types) and all(
        info[2] == t and (j < 3 or info[16] == j - 1 or info[16] == 2)
        for j, (info, t) in enumerate(zip(infos, types, strict=True))
    )
    dofs = sum(1 for info in infos if info[2] in (pb.JOINT_PRISMATIC, pb.JOINT_REVOLUTE))
    answers = []
    for name, call in (
        ("getJointState(0)", lambda: pb.getJointState(body, 0, physicsClientId=cid)),
        ("getLinkState(2)", lambda: pb.getLinkState(body, 2, physicsClientId=cid)),
    ):
        try:
            call()
            answers.append(f"{name} ok")
        except pb.error as exc:
            answers.append(f"{name} fails ({exc})")
    margin = pb.getDynamicsInfo(body, 2, physicsClientId=cid)[11]
    pb.changeDynamics(body, 2, collisionMargin=1e-6, physicsClientId=cid)
    margin_after = pb.getDynamicsInfo(body, 2, physicsClientId=cid)[11]
    pb.disconnect(cid)
    return (
        f"N={n_feet}: links written {len(types)}, joints built {n} ({dofs} dofs), "
        f"types and order as written: {in_order}; {'; '.join(answers)}; walls margin {margin} m, "
        f"after changeDynamics(collisionMargin=1e-6) {margin_after} m"
    )


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        print(probe(int(arg)))
