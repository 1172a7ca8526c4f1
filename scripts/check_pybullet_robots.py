"""Robot files written elsewhere: pybullet_data's A1, Laikago and Mini Cheetah URDFs.

    python3 scripts/check_pybullet_robots.py [target/release/rhyloc]

pybullet_data comes from an installed `pybullet_data` package, or else from the pybullet
3.2.7 wheel (downloaded once with pip into target/pybullet-3.2.7/, only the three robots'
folders unpacked). Checks:
1. `rhyloc robot init` on `a1/a1.urdf`, `laikago/laikago_toes.urdf` and
   `mini_cheetah/mini_cheetah.urdf` writes profiles on which `rhyloc robot check` and
   `rhyloc sim --robot P --seconds 10` stand each robot (no fall, tilt below 0.2 rad);
   Laikago's base is found z forward and y up with its right ab/ad joints reversed, the
   Mini Cheetah's thighs are balanced.
2. The shipped A1-class policy runs on `a1.urdf` with no `--robot` and no flag, within 5 %
   of its speed on the bundled model (`deploy --sim --command 1,0,0 --duration 8`).
Exits non-zero, naming the failed check; prints why and exits 0 when pybullet_data cannot
be had (no network, no wheel for this Python).
"""
import json
import os
import subprocess
import sys
import tempfile
import zipfile

VERSION = "3.2.7"
ROBOTS = ("a1", "laikago", "mini_cheetah")
MAX_TILT_RAD = 0.2
SPEED_TOL = 0.05
POLICY = "assets/policies/a1_class_rhy_inc.safetensors"


def fail(what):
    print(f"check_pybullet_robots: FAILED: {what}", file=sys.stderr)
    sys.exit(1)


def data_dir():
    """pybullet_data's folder, or None with the reason printed."""
    try:
        import pybullet_data  # noqa: PLC0415

        return pybullet_data.getDataPath()
    except ImportError:
        pass
    cache = os.path.join("target", f"pybullet-{VERSION}")
    root = os.path.join(cache, "pybullet_data")
    if all(os.path.isdir(os.path.join(root, r)) for r in ROBOTS):
        return root
    os.makedirs(cache, exist_ok=True)
    got = subprocess.run(
        [sys.executable, "-m", "pip", "download", "--quiet", "--no-deps", "--only-binary=:all:",
         f"pybullet=={VERSION}", "-d", cache],
        capture_output=True, text=True)
    wheels = [f for f in os.listdir(cache) if f.endswith(".whl")]
    if got.returncode != 0 or not wheels:
        print(f"check_pybullet_robots: skipped: no pybullet {VERSION} wheel ({got.stderr.strip()[-200:]})")
        return None
    with zipfile.ZipFile(os.path.join(cache, wheels[0])) as z:
        for name in z.namelist():
            if any(name.startswith(f"pybullet_data/{r}/") for r in ROBOTS):
                z.extract(name, cache)
    os.remove(os.path.join(cache, wheels[0]))
    return root


def rhyloc(binary, *args):
    """Runs rhyloc; (exit code, parsed JSON stdout or None, stderr)."""
    p = subprocess.run([binary, *args], capture_output=True, text=True)
    try:
        out = json.loads(p.stdout) if p.stdout.strip() else None
    except json.JSONDecodeError:
        out = None
    return p.returncode, out, p.stderr


def stands(binary, urdf, profile):
    code, r, err = rhyloc(binary, "robot", "init", urdf, "--out", profile, "--force", "--json")
    if code != 0 or r is None:
        fail(f"robot init {urdf}: exit {code}: {err.strip()}")
    code, _, err = rhyloc(binary, "robot", "check", profile, "--json")
    if code != 0:
        fail(f"robot check {profile}: exit {code}: {err.strip()}")
    code, s, err = rhyloc(binary, "sim", "--robot", profile, "--seconds", "10", "--json")
    if code != 0 or s["fell"] or s["max_tilt_rad"] >= MAX_TILT_RAD:
        fail(f"sim --robot {profile} --seconds 10: exit {code}, {s}: {err.strip()}")
    print(f"check_pybullet_robots: {os.path.basename(urdf)}: base forward {r['base_forward']}, "
          f"up {r['base_up']}, reversed {r['reversed_joints']}, kp {r['kp']}; stands 10 s "
          f"(tilt {s['max_tilt_rad']:.4f} rad, height {s['base_height_final_m']:.3f} m)")
    return r


def speed(binary, *extra):
    code, d, err = rhyloc(binary, "deploy", "--sim", "--policy", POLICY, "--command", "1,0,0",
                          "--duration", "8", "--json", *extra)
    if code != 0 or d is None or d["fell"]:
        fail(f"deploy --sim --policy {POLICY} {' '.join(extra)}: exit {code}: {err.strip()[-400:]}")
    return d["mean_speed_mps"]


def main():
    binary = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else "target/release/rhyloc")
    data = data_dir()
    if data is None:
        return
    with tempfile.TemporaryDirectory() as tmp:
        a1 = stands(binary, os.path.join(data, "a1", "a1.urdf"), os.path.join(tmp, "a1.toml"))
        if (a1["base_forward"], a1["base_up"], a1["reversed_joints"]) != ("+x", "+z", []):
            fail(f"a1.urdf: expected the base x forward, z up and no reversed joint: {a1}")
        lk = stands(binary, os.path.join(data, "laikago", "laikago_toes.urdf"),
                    os.path.join(tmp, "laikago.toml"))
        want = ["FR_hip_motor_2_chassis_joint", "RR_hip_motor_2_chassis_joint"]
        if (lk["base_forward"], lk["base_up"], lk["reversed_joints"]) != ("+z", "+y", want):
            fail(f"laikago_toes.urdf: expected z forward, y up and {want} reversed: {lk}")
        mc = stands(binary, os.path.join(data, "mini_cheetah", "mini_cheetah.urdf"),
                    os.path.join(tmp, "mc.toml"))
        if len(mc["inertia_balanced"]) != 4:
            fail(f"mini_cheetah.urdf: expected its four thighs balanced: {mc['inertia_balanced']}")
    on_bundled = speed(binary)
    on_a1 = speed(binary, "--urdf", os.path.join(data, "a1", "a1.urdf"))
    if abs(on_a1 - on_bundled) > SPEED_TOL * on_bundled:
        fail(f"the A1-class policy on a1.urdf: {on_a1:.3f} m/s against {on_bundled:.3f} on the bundled model")
    print(f"check_pybullet_robots: the A1-class policy without --robot: {on_a1:.3f} m/s on a1.urdf, "
          f"{on_bundled:.3f} on the bundled model")


if __name__ == "__main__":
    main()
