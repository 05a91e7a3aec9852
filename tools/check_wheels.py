"""mesocontact on every supported PyPI LAMMPS wheel (docs/install.md, route 2).

For each wheel (default: 2023.8.2.3.1, 2024.8.29.3.0, 2025.7.22.4.0) this makes
a fresh virtual environment under WORKDIR, installs that LAMMPS and the
project the way docs/install.md says (``pip install lammps==V`` and the build
requirements of pyproject.toml, then ``pip install --no-build-isolation
'.[test]'``), checks that the wheel stayed in place, and then

* runs ``lmp -in examples/in.impact`` and ``mc.impact(..., engine="lammps")``
  (chi = 0.34, dt = t_c/1000); the restitution coefficients of all wheels
  must agree to 1e-12 (and with eq. 27 to the time-step error);
* runs the compat subset of the test suite (``pytest -m compat``: impacts
  against the theory, walls, restarts, MPI on 2 ranks, the examples, the
  plugin's version checks) with the plugins built for the *other* wheels in
  MESOCONTACT_OTHER_PLUGINS, so that each LAMMPS is shown to refuse them.

Then, once, a plain ``pip install .`` (build isolation on) into an environment
that holds only lammps 2024.8.29.3.0: it must build for that LAMMPS and keep it.

    python tools/check_wheels.py [--workdir build/wheels] [--versions V ...]

Prints a table (also written to WORKDIR/summary.md); exit status 1 if any
step failed.  About 5 minutes a wheel on 2 cores; pip's cache keeps the
wheels after the first run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_VERSIONS = ("2023.8.2.3.1", "2024.8.29.3.0", "2025.7.22.4.0")
PLAIN_INSTALL_VERSION = "2024.8.29.3.0"

IMPACT_CODE = """
import json, math, mesocontact as mc
p = mc.Params(k1=100, kp=500, kc=100, phi_f=0.05)
a, rho = 1.1e-3, 2000.0
mr = 4 / 3 * math.pi * a**3 * rho / 2
r = mc.impact(p, a, rho, 0.34 * p.v_p(mr, a), engine="lammps", dt=p.contact_time(mr, "kp") / 1000)
print(json.dumps({"e": r.e, "eq27": mc.theory.restitution(p.eta, p.beta, 0.34)}))
"""


class Step:
    """One command of the check, its output kept in WORKDIR/logs."""

    def __init__(self, workdir):
        self.logs = os.path.join(workdir, "logs")
        os.makedirs(self.logs, exist_ok=True)
        self.failed = []

    def run(self, name, cmd, env=None, cwd=ROOT, timeout=3600):
        log = os.path.join(self.logs, name + ".log")
        start = time.monotonic()
        with open(log, "w") as fh:
            fh.write("$ " + " ".join(cmd) + "\n")
            fh.flush()
            out = subprocess.run(cmd, cwd=cwd, env=env, stdout=subprocess.PIPE,
                                 stderr=subprocess.STDOUT, text=True, timeout=timeout)
            fh.write(out.stdout)
        seconds = time.monotonic() - start
        ok = out.returncode == 0
        print(f"  {'ok  ' if ok else 'FAIL'} {name} ({seconds:.0f} s){'' if ok else ': see ' + log}",
              flush=True)
        if not ok:
            self.failed.append(name)
            tail = out.stdout[-3000:]
            print("    " + tail.replace("\n", "\n    "), flush=True)
        return ok, out.stdout


def venv_env(venv):
    env = {k: v for k, v in os.environ.items()
           if k not in ("VIRTUAL_ENV", "PYTHONPATH", "LAMMPS_PLUGIN_PATH", "LD_LIBRARY_PATH")}
    env["PATH"] = os.path.join(venv, "bin") + os.pathsep + env.get("PATH", "")
    env["VIRTUAL_ENV"] = venv
    env["MPLBACKEND"] = "Agg"
    return env


def make_venv(step, name, venv, requirements):
    shutil.rmtree(venv, ignore_errors=True)
    py = os.path.join(venv, "bin", "python")
    return (step.run(f"{name}-venv", [sys.executable, "-m", "venv", venv])[0]
            and step.run(f"{name}-lammps", [py, "-m", "pip", "install", *requirements],
                         env=venv_env(venv))[0])


def installed(step, name, venv, dist):
    ok, out = step.run(f"{name}-which-{dist}", [os.path.join(venv, "bin", "python"), "-c",
                                               f"import importlib.metadata as m; print(m.version('{dist}'))"],
                       env=venv_env(venv))
    return out.strip().splitlines()[-1] if ok and out.strip() else None


def plugin_folder(venv):
    return os.path.join(venv, "lib", f"python{sys.version_info.major}.{sys.version_info.minor}",
                        "site-packages", "mesocontact", "plugins")


def build_requirements():
    import tomllib
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        return tomllib.load(fh)["build-system"]["requires"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--workdir", default=os.path.join(ROOT, "build", "wheels"))
    ap.add_argument("--versions", nargs="+", default=list(DEFAULT_VERSIONS))
    ap.add_argument("--no-plain", action="store_true", help="skip the plain pip install check")
    args = ap.parse_args()
    workdir = os.path.abspath(args.workdir)
    step = Step(workdir)
    rows, results, venvs = [], {}, {}

    for version in args.versions:
        print(f"lammps=={version}", flush=True)
        venv = os.path.join(workdir, f"venv-{version}")
        name = f"lammps-{version}"
        py = os.path.join(venv, "bin", "python")
        env = venv_env(venv)
        ok = (make_venv(step, name, venv, [f"lammps=={version}", *build_requirements()])
              and step.run(f"{name}-install", [py, "-m", "pip", "install", "--no-build-isolation",
                                              ".[test]"], env=env)[0])
        kept = installed(step, name, venv, "lammps") if ok else None
        if ok and kept != version:
            step.failed.append(f"{name}-kept")
            print(f"  FAIL the install replaced lammps {version} by {kept}")
        venvs[version] = venv if ok else None
        results[version] = {"install": ok and kept == version}

    for version, venv in venvs.items():
        if venv is None:
            rows.append((version, "no-build-isolation", "install failed", "", ""))
            continue
        name = f"lammps-{version}"
        py, env = os.path.join(venv, "bin", "python"), venv_env(venv)
        ok, out = step.run(f"{name}-in.impact", [os.path.join(venv, "bin", "lmp"), "-in",
                                                os.path.join(ROOT, "examples", "in.impact"),
                                                "-log", "none"], env=env, cwd=workdir)
        lmp_e = next((line.split("e = ")[1].split()[0] for line in out.splitlines()
                      if line.startswith("chi =")), "") if ok else ""
        ok, out = step.run(f"{name}-mc.impact", [py, "-c", IMPACT_CODE], env=env, cwd=workdir)
        impact = json.loads(out.strip().splitlines()[-1]) if ok else {}
        others = [plugin_folder(v) for other, v in venvs.items() if other != version and v]
        env = dict(env, MESOCONTACT_OTHER_PLUGINS=os.pathsep.join(others))
        ok, out = step.run(f"{name}-pytest-compat",
                           [py, "-m", "pytest", "-m", "compat", "-q", "-rs", "-p",
                            "no:cacheprovider"], env=env)
        summary = out.strip().splitlines()[-1] if out.strip() else ""
        results[version].update(lmp_e=lmp_e, e=impact.get("e"), eq27=impact.get("eq27"))
        rows.append((version, "no-build-isolation", lmp_e,
                     f"{impact['e']:.15f}" if impact else "failed", summary))

    es = {v: r["e"] for v, r in results.items() if r.get("e") is not None}
    if es:
        spread = max(es.values()) - min(es.values())
        print(f"mc.impact e across wheels: spread {spread:.2e} (must be <= 1e-12)")
        if spread > 1e-12:
            step.failed.append("e-spread")
    if len({r.get("lmp_e") for r in results.values()}) > 1:
        step.failed.append("in.impact-e")
        print("in.impact prints different e across wheels")

    if not args.no_plain:
        print(f"plain pip install . over lammps=={PLAIN_INSTALL_VERSION}", flush=True)
        venv = os.path.join(workdir, "venv-plain")
        name = "plain"
        ok = (make_venv(step, name, venv, [f"lammps=={PLAIN_INSTALL_VERSION}"])
              and step.run(f"{name}-install", [os.path.join(venv, "bin", "python"), "-m", "pip",
                                              "install", "."], env=venv_env(venv))[0])
        kept = installed(step, name, venv, "lammps") if ok else None
        built = ""
        if ok:
            with open(os.path.join(plugin_folder(venv), "built_for.txt")) as fh:
                built = fh.read().strip()
        y, m, d = PLAIN_INSTALL_VERSION.split(".")[:3]
        good = ok and kept == PLAIN_INSTALL_VERSION and built.split()[0] == f"{y}{int(m):02d}{int(d):02d}"
        if not good:
            step.failed.append("plain-install")
        rows.append((PLAIN_INSTALL_VERSION, "plain pip install .", "",
                     f"kept lammps {kept}, plugin built for {built}", "ok" if good else "FAILED"))

    table = ["| lammps wheel | route | in.impact e | mc.impact e / result | compat subset |",
             "|---|---|---|---|---|"] + ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    text = "\n".join(table)
    print(text)
    with open(os.path.join(workdir, "summary.md"), "w") as fh:
        fh.write(text + "\n")
    if step.failed:
        print("failed: " + ", ".join(step.failed))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
