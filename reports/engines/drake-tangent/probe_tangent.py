"""Drake's finger-wall contact with ``walls = "tangent"`` against the exact contact, around
an ellipse, in the backend's own model (``model_for`` + ``_Stepper.place_tangent``).

For each direction ``t`` (deg) the finger is put ``depth`` into the object along the exact
contact normal there: a disc at the ellipse's boundary point with normal angle t; an elliptic
finger (turned by ``finger_angle``) touching the ellipse along that normal. The object is
moved to ``pose`` first (so the object-to-world transforms are exercised). Printed per t: the
angle between Drake's reported normal (``nhat_BA_W``, towards the finger) and the exact one
(deg), Drake's depth against the exact depth, and the contact point's distance from the exact
midpoint of the two touching points; then the worst of each and the CPU time of one
``place_tangent`` (mean of the calls).

The exact contact is computed independently of ``tangent.ellipse_contact``: a disc's normal is
the ellipse's gradient at the boundary point; an elliptic finger is placed by support points
(the object's boundary point with outward normal n, the finger's with outward normal -n).

Run: .venv/bin/python reports/engines/drake-tangent/probe_tangent.py SCENARIO [depth=3e-6]
       [pose=x,y,theta_deg]   (SCENARIO: disc-ellipse or ellipse-ellipse)
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

import pushpose
from pushpose.engines.drake.backend import _Stepper, model_for, set_pose
from pushpose.geometry import make_finger

ROOT = Path(__file__).resolve().parents[3]


def boundary_point(a: float, b: float, phi: float) -> np.ndarray:
    """The ellipse's point whose outward normal is at angle phi (from its gradient)."""
    # gradient of x^2/a^2 + y^2/b^2 at (a cos t, b sin t) is along (cos t / a, sin t / b)
    t = math.atan2(b * math.sin(phi), a * math.cos(phi))
    return np.array([a * math.cos(t), b * math.sin(t)])


def main(argv: list[str]) -> int:
    name = argv[0]
    opt = dict(x.split("=") for x in argv[1:])
    depth = float(opt.get("depth", 3e-6))
    px, py, pth = (float(v) for v in opt.get("pose", "0.01,-0.02,30").split(","))
    sc = pushpose.load_scenario(ROOT / "scenarios" / f"{name}.toml")
    sim = pushpose.make_backend("drake")
    settings = sim.settings_for(sc)
    pm, obj = model_for(sc, settings)
    st = _Stepper(pm)
    finger = make_finger(sc.finger)
    th = math.radians(pth)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    worst_n = worst_d = worst_p = 0.0
    cpu, calls = 0.0, 0
    fq = pm.finger_q
    for t_deg in np.arange(0.0, 360.0, 7.5):
        phi = math.radians(t_deg)
        n = np.array([math.cos(phi), math.sin(phi)])
        p_obj = boundary_point(obj.a, obj.b, phi)
        if hasattr(finger, "radius"):
            centre = p_obj + (finger.radius - depth) * n
            p_fin = centre - finger.radius * n
        else:  # finger axes turned by its angle; its outward normal at the contact is -n
            psi = float(finger.angle) - th  # the finger's angle relative to the object
            m = -n
            c, s = math.cos(psi), math.sin(psi)
            m_f = np.array([c * m[0] + s * m[1], -s * m[0] + c * m[1]])
            q = boundary_point(finger.a, finger.b, math.atan2(m_f[1], m_f[0]))
            q = np.array([c * q[0] - s * q[1], s * q[0] + c * q[1]])
            centre = p_obj - q - depth * n
            p_fin = centre + q
        x = st.qv()
        set_pose(pm, x, (px, py, th))
        cw = rot @ centre + np.array([px, py])
        x[fq : fq + 3] = [cw[0], cw[1], 0.0]
        st.set_qv(x)
        c0 = time.process_time()
        st.place_tangent()
        cpu += time.process_time() - c0
        calls += 1
        res = st.contact_results()
        pairs = [
            res.point_pair_contact_info(k).point_pair()
            for k in range(res.num_point_pair_contacts())
            if pm.finger_id
            in (
                res.point_pair_contact_info(k).point_pair().id_A,
                res.point_pair_contact_info(k).point_pair().id_B,
            )
        ]
        if len(pairs) != 1:
            ins = pm.plant.get_geometry_query_input_port().Eval(st.pctx).inspector()
            names = ", ".join(f"{ins.GetName(p.id_A)}/{ins.GetName(p.id_B)} {p.depth:.3g} m" for p in pairs)
            print(f"t={t_deg:6.1f}: {len(pairs)} finger pairs: {names}")
            worst_n = math.inf
            continue
        pr = pairs[0]
        nh = np.asarray(pr.nhat_BA_W)[:2]
        if pr.id_B == pm.finger_id:
            nh = -nh  # towards the finger
        n_w = rot @ n
        err = abs(math.degrees(math.atan2(n_w[0] * nh[1] - n_w[1] * nh[0], n_w @ nh)))
        mid = rot @ (0.5 * (p_obj + p_fin)) + np.array([px, py])
        p_drake = 0.5 * (np.asarray(pr.p_WCa) + np.asarray(pr.p_WCb))[:2]
        derr, perr = abs(pr.depth - depth), float(np.linalg.norm(p_drake - mid))
        worst_n, worst_d, worst_p = max(worst_n, err), max(worst_d, derr), max(worst_p, perr)
        print(f"t={t_deg:6.1f}: normal error {err:.2e} deg, depth {pr.depth:.6e} m, point off {perr:.2e} m")
    print(
        f"{name}: worst normal error {worst_n:.3g} deg, worst depth error {worst_d:.3g} m, worst point "
        f"error {worst_p:.3g} m (depth {depth:g} m, object pose {px}, {py}, {pth} deg); "
        f"place_tangent {1e6 * cpu / calls:.0f} us CPU per call"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
