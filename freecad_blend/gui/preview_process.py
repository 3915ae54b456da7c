"""The task panel's preview, computed by a ``freecadcmd`` child process so the GUI never blocks.

Why a process and not a thread: see :mod:`freecad_blend.features.preview_worker`. This side owns
the child (a ``QProcess``, so its output arrives through the event loop), writes the base shape
as a BREP for every request, and hands the triangles of the answer to the panel. At most one
request is in flight: a newer one supersedes it by killing the child, which is restarted for the
new request (``freecadcmd`` starts in a fraction of a second; an OCCT computation cannot be
interrupted any other way). The child stays alive between requests.
"""

import json
import os
import shutil
import tempfile
import time

import FreeCAD as App
from PySide import QtCore

from freecad_blend.features.preview_worker import TAG

#: the Python line the child runs
WORKER_CODE = "import freecad_blend.features.preview_worker as w; w.main()"
_ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

__all__ = ["PreviewProcess", "freecadcmd_path"]


def freecadcmd_path():
    """The console FreeCAD next to the running one (``bin/freecadcmd``), else on ``PATH``."""
    home = App.getHomePath()
    for name in ("freecadcmd", "FreeCADCmd", "freecadcmd.exe", "FreeCADCmd.exe"):
        path = os.path.join(home, "bin", name)
        if os.path.isfile(path) and os.access(path, os.X_OK):
            return path
    for name in ("freecadcmd", "FreeCADCmd"):
        path = shutil.which(name)
        if path:
            return path
    return None


class PreviewProcess:
    """Runs preview requests in a child process; ``on_answer(answer, mesh)`` gets each result.

    ``answer`` is the worker's dict (``faces``, ``seconds``, ``propagated`` or ``error``) plus
    ``elapsed`` (seconds from :meth:`request` to the answer, start-up included); ``mesh`` is
    ``(points, triangles)`` numpy arrays, or None with an error.
    """

    def __init__(self, on_answer):
        self.on_answer = on_answer
        self.process = None
        self.folder = tempfile.mkdtemp(prefix="blend-preview-")
        self.serial = 0
        self.pending = None  # the request waiting for the child to be ready
        self.running = None  # the request the child is computing
        self.started_at = None
        self.ready = False
        self.buffer = b""
        self.killed = 0  # requests superseded or cancelled while running
        self.starts = 0  # child processes started

    @property
    def busy(self):
        """True while a request is waiting for or being computed by the child."""
        return self.pending is not None or self.running is not None

    def elapsed(self):
        return time.perf_counter() - self.started_at if self.started_at is not None else 0.0

    def request(self, shape, edges, radius, *, setback, setbacks, tolerance, deflection):
        """Compute the preview of these arguments; a request still running is superseded."""
        if self.busy:
            self._kill()
        self.serial += 1
        brep = os.path.join(self.folder, f"base-{self.serial}.brep")
        shape.exportBrep(brep)
        self.pending = {
            "id": self.serial,
            "brep": brep,
            "edges": edges,
            "radius": radius,
            "setback": setback,
            "setbacks": list(setbacks),
            "tolerance": tolerance,
            "deflection": deflection,
            "out": os.path.join(self.folder, f"preview-{self.serial}.npz"),
        }
        self.started_at = time.perf_counter()
        if self.process is None:
            self._start()
        elif self.ready:
            self._send()
        return self.serial

    def cancel(self):
        """Stop the running request (the child is killed); nothing is reported for it."""
        if self.busy:
            self._kill()
        self.started_at = None

    def shutdown(self):
        """Stop the child and remove the temporary files."""
        self.cancel()
        if self.process is not None:
            self.process.closeWriteChannel()
            if not self.process.waitForFinished(2000):
                self.process.kill()
                self.process.waitForFinished(1000)
            self.process = None
        shutil.rmtree(self.folder, ignore_errors=True)

    # ---- the child ------------------------------------------------------------------------

    def _start(self):
        program = freecadcmd_path()
        if program is None:
            self._fail("freecadcmd was not found next to FreeCAD or on PATH")
            return
        process = QtCore.QProcess()
        env = QtCore.QProcessEnvironment.systemEnvironment()
        paths = [_ROOT] + [p for p in env.value("PYTHONPATH", "").split(os.pathsep) if p]
        env.insert("PYTHONPATH", os.pathsep.join(paths))
        process.setProcessEnvironment(env)
        process.setProcessChannelMode(QtCore.QProcess.MergedChannels)
        process.readyReadStandardOutput.connect(lambda: self._read(process))
        process.finished.connect(lambda *_args: self._finished(process))
        self.process = process
        self.ready = False
        self.buffer = b""
        self.starts += 1
        process.start(program, ["-c", WORKER_CODE])

    def _kill(self):
        """Drop the child with whatever it computes; the next request starts a new one."""
        self.killed += 1
        process, self.process = self.process, None
        self.pending = self.running = None
        if process is not None:
            # Its signals still arrive: _read and _finished ignore a process that is not ours.
            process.kill()
            process.waitForFinished(1000)

    def _send(self):
        request, self.pending = self.pending, None
        self.running = request
        self.process.write(QtCore.QByteArray((json.dumps(request) + "\n").encode("utf-8")))

    def _read(self, process):
        if process is not self.process:
            return
        self.buffer += bytes(process.readAllStandardOutput())
        *lines, self.buffer = self.buffer.split(b"\n")
        for raw in lines:
            line = raw.decode("utf-8", "replace")
            if not line.startswith(TAG):
                continue
            message = json.loads(line[len(TAG) :])
            if message.get("ready"):
                self.ready = True
                if self.pending is not None:
                    self._send()
                continue
            if self.running is None or message.get("id") != self.running["id"]:
                continue
            self._answer(message)

    def _answer(self, message):
        import numpy as np

        request, self.running = self.running, None
        message["elapsed"] = self.elapsed()
        self.started_at = None
        mesh = None
        if "error" not in message:
            with np.load(request["out"]) as data:
                mesh = (data["points"], data["triangles"])
            os.remove(request["out"])
        os.remove(request["brep"])
        self.on_answer(message, mesh)

    def _finished(self, process):
        if process is not self.process:
            return
        # The child died on its own (a crash inside OCCT): report it, restart on the next request.
        self.process = None
        output = self.buffer.decode("utf-8", "replace").strip().splitlines()
        if self.busy:
            last = output[-1] if output else f"exit code {process.exitCode()}"
            self.pending = self.running = None
            self._fail(f"the preview process stopped ({last})")

    def _fail(self, reason):
        self.pending = self.running = None
        elapsed = self.elapsed()
        self.started_at = None
        self.on_answer({"id": self.serial, "error": reason, "elapsed": elapsed}, None)
