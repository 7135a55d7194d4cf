"""How producers run the project: commands from the project root with its packages on
PYTHONPATH, a work folder for their outputs, and the thread count of timed runs."""
import json
import os
import shlex
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


class ProducerError(RuntimeError):
    """A command a producer ran failed (the message names the command and its stderr)."""


class Context:
    def __init__(self, work, threads=2, verbose=True):
        self.root = ROOT
        self.work = Path(work)
        self.work.mkdir(parents=True, exist_ok=True)
        self.threads = int(threads)        # NUMBA_NUM_THREADS of the timed runs (buried_source)
        self.verbose = verbose
        self._cache = {}

    def env(self, threads=1):
        env = dict(os.environ)
        env["PYTHONPATH"] = str(self.root) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env["NUMBA_NUM_THREADS"] = str(threads)
        return env

    def run(self, args, threads=1):
        """Run `python ARGS...` (args without the interpreter) from the project root; stdout."""
        cmd = [sys.executable] + [str(a) for a in args]
        if self.verbose:
            print("  $ python " + " ".join(shlex.quote(str(a)) for a in args), flush=True)
        r = subprocess.run(cmd, cwd=self.root, env=self.env(threads), capture_output=True, text=True)
        if r.returncode != 0:
            raise ProducerError(f"`python {' '.join(map(str, args))}` exited {r.returncode}: {r.stderr.strip()[-2000:]}")
        return r.stdout

    def out(self, name):
        """A fresh-or-reused output folder inside the work folder."""
        d = self.work / name
        d.mkdir(parents=True, exist_ok=True)
        return d

    def read_json(self, path):
        return json.loads(Path(path).read_text())

    def dem_sample(self, preset=1042, seed=1):
        """The seeded DEM sample: the one `python -m dem_validation tables` built in this work
        folder if there is one, otherwise `python -m dem_validation sample` builds it."""
        key = ("sample", preset, seed)
        if key not in self._cache:
            from dem_validation.sample import Sample
            path = self.work / f"dem_tables_{preset}" / "sample.npz"
            if not path.exists() or seed != 1:
                d = self.out(f"dem_sample_{preset}_seed{seed}")
                path = d / "sample.npz"
                if not path.exists():
                    self.run(["-m", "dem_validation", "sample", "--preset", preset, "--seed", seed, "--out", d])
            self._cache[key] = Sample.load(path)
        return self._cache[key]
